//! The real-time path allocates nothing: a counting global allocator watches every controller's
//! `step`, the virtual rig's `step` and the numerical substructure's `complete`/`advance` over a
//! few thousand samples of the paper's test. Only the test's own thread is counted: under load
//! the harness's main thread may allocate meanwhile (its "running for over 60 seconds" notice),
//! which once showed up here as 4 allocations.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::path::Path;
use std::sync::atomic::{AtomicUsize, Ordering};

use dss::controller::ControllerInput;
use dss::{TestConfig, simulation};
use dss_rig::{Rig, VirtualRig};
use dss_structure::build_realtime;

struct Counting;

static COUNT: AtomicUsize = AtomicUsize::new(0);
thread_local! {
    /// Counting is on for this thread (const-initialised, no destructor: reading it allocates
    /// nothing and works during thread teardown).
    static ARMED: Cell<bool> = const { Cell::new(false) };
}

fn armed() -> bool {
    ARMED.try_with(Cell::get).unwrap_or(false)
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        if armed() {
            COUNT.fetch_add(1, Ordering::Relaxed);
        }
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        if armed() {
            COUNT.fetch_add(1, Ordering::Relaxed);
        }
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

#[test]
fn the_loop_allocates_nothing() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/enokida2016.toml");
    for (scheme, form) in [
        ("hs", "reduced"),
        ("lsc", "reduced"),
        ("nlsc", "reduced"),
        ("nlsc", "block"),
    ] {
        let cfg = TestConfig::load(
            &path,
            &[
                format!("controller.scheme={scheme}"),
                format!("controller.nlsc_form={form}"),
                "controller.hs.order=3".to_string(),
                "controller.hs.horizon=0.006".to_string(),
                "controller.hs.inverse_actuator=75.0".to_string(),
            ],
        )
        .unwrap();
        let design = simulation::design(&cfg).unwrap();
        let mut ctl = simulation::build_controller(&cfg, Some(&design)).unwrap();
        let mut ns = build_realtime(&cfg.numerical, &cfg.integrator, cfg.sample_time).unwrap();
        let mut rig = VirtualRig::new(&cfg.rig).unwrap();
        let mut m = rig.start().unwrap();
        COUNT.store(0, Ordering::SeqCst);
        ARMED.with(|a| a.set(true));
        for k in 0..5000 {
            let ag = 2.0 * (k as f64 * 0.008).sin();
            ns.complete(ag, -m.f_p);
            let kin = ns.interface();
            let out = ctl.step(&ControllerInput {
                t: k as f64 * 1e-3,
                ground_acc: ag,
                x_n: kin.x,
                v_n: kin.v,
                a_n: kin.a,
                x_p: m.x_p,
                f_p: m.f_p,
            });
            m = rig.step(out.u).unwrap();
            ns.advance();
        }
        ARMED.with(|a| a.set(false));
        assert_eq!(
            COUNT.load(Ordering::SeqCst),
            0,
            "{scheme} ({form}): allocations in the loop"
        );
    }
}
