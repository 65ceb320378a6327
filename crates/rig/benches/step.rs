//! Cost of one `Rig::step` of the virtual rig (10 sub-steps per sample unless stated).
//!
//! `CARGO_TARGET_DIR=/work/targets/rig cargo bench -p dss-rig --bench step`

use criterion::{Criterion, criterion_group, criterion_main};
use dss_rig::{
    FlowModel, LinearOutput, LinearSpec, Rig, RigSpec, ServoValveSpec, SpecimenSpec, TransferSpec,
    VirtualRig,
};
use dss_structure::HysteresisSpec;
use std::hint::black_box;

fn bench_spec(c: &mut Criterion, name: &str, spec: RigSpec) {
    let mut rig = VirtualRig::new(&spec).expect("valid bench spec");
    rig.start().expect("start");
    let mut k = 0u64;
    c.bench_function(name, |b| {
        b.iter(|| {
            k += 1;
            // A 2 Hz, 20 mm sine: keeps the rig within its limits indefinitely.
            let u = 0.02 * (k as f64 * 2.0 * std::f64::consts::PI * 2e-3).sin();
            black_box(rig.step(black_box(u)).expect("finite command"))
        })
    });
}

fn benches(c: &mut Criterion) {
    bench_spec(
        c,
        "step/first-order (enokida2016, 10 sub-steps)",
        RigSpec::enokida2016(),
    );
    bench_spec(
        c,
        "step/first-order, ideal sensors",
        RigSpec::enokida2016().with_ideal_sensors(),
    );
    let mut frac = RigSpec::enokida2016();
    frac.delay = 6.37e-3;
    bench_spec(c, "step/first-order, tau = 6.37 ms (split sub-step)", frac);
    let mut hyst = RigSpec::enokida2016();
    hyst.specimen = SpecimenSpec::hysteretic(114.3, 354.6, HysteresisSpec::enokida2016());
    bench_spec(c, "step/first-order, trilinear specimen", hyst);
    let mut sv = RigSpec::enokida2016();
    if let TransferSpec::FirstOrder(f) = &mut sv.transfer {
        f.servo_valve = Some(ServoValveSpec {
            frequency: 150.0,
            damping: 0.7,
        });
    }
    bench_spec(c, "step/first-order + servo-valve", sv);
    bench_spec(
        c,
        "step/servo-hydraulic linearised (exact)",
        RigSpec::enokida2016_servo_hydraulic(),
    );
    // The same actuator as a linear displacement model (examples/linear-displacement-rig.toml).
    let mut disp = RigSpec::enokida2016_servo_hydraulic();
    disp.transfer = TransferSpec::Linear(LinearSpec {
        output: LinearOutput::Displacement,
        den: Some(vec![
            10.0,
            14944.68915,
            35973464.56,
            34253211470.0,
            22012746200000.0,
            1325759261000000.0,
        ]),
        num_command: Some(vec![1325759261000000.0]),
        num_force: Some(vec![-1.0, -1494.468915, -1119171.456, -155446269.3]),
        ..LinearSpec::default()
    });
    bench_spec(c, "step/linear, displacement form (5 states)", disp);
    // The force form of examples/linear-rig.toml (oil column, 3 states with the specimen).
    let mut force = RigSpec::enokida2016();
    force.delay = 0.004;
    force.transfer = TransferSpec::Linear(LinearSpec {
        den: Some(vec![1.0, 175.0]),
        num_command: Some(vec![1.49252775e9]),
        num_displacement: Some(vec![-2.478175e7, -1.49252775e9]),
        ..LinearSpec::default()
    });
    bench_spec(c, "step/linear, force form (3 states)", force);
    let mut orifice = RigSpec::enokida2016_servo_hydraulic();
    if let TransferSpec::ServoHydraulic(s) = &mut orifice.transfer {
        s.flow = FlowModel::Orifice;
    }
    bench_spec(c, "step/servo-hydraulic orifice (RK4)", orifice);
    let mut csi_hyst = RigSpec::enokida2016_servo_hydraulic();
    csi_hyst.specimen = SpecimenSpec::hysteretic(114.3, 354.6, HysteresisSpec::enokida2016());
    bench_spec(
        c,
        "step/servo-hydraulic, trilinear specimen (RK4)",
        csi_hyst,
    );
}

criterion_group!(rig_step, benches);
criterion_main!(rig_step);
