//! The real-time path allocates nothing: `complete` and `advance` of every scheme, with every
//! law, in the shear-building and the matrix (banded) form, under a counting global allocator
//! (this test binary only). The offline implicit Newmark allocates nothing per step or Newton
//! iteration beyond the response's rows.

use dss_structure::{
    HysteresisSpec, IntegratorSpec, NewmarkOptions, RayleighSpec, RealTimeStructure,
    ShearBuildingSpec, StoreySpec, build_realtime, simulate,
};
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

struct Counting;

thread_local! {
    static COUNT: Cell<usize> = const { Cell::new(0) };
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        COUNT.with(|c| c.set(c.get() + 1));
        // SAFETY: forwarding to the system allocator with the caller's layout.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: `ptr` was allocated by `System` with this layout.
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        COUNT.with(|c| c.set(c.get() + 1));
        // SAFETY: as above.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn allocations() -> usize {
    COUNT.with(|c| c.get())
}

fn storey(h: HysteresisSpec) -> StoreySpec {
    StoreySpec {
        damping: 1.0e3,
        hysteresis: h,
    }
}

#[test]
fn complete_and_advance_do_not_allocate() {
    // The counter does see allocations.
    let c0 = allocations();
    let v: Vec<u8> = Vec::with_capacity(16);
    assert!(allocations() > c0);
    drop(v);
    let laws = [
        HysteresisSpec::Linear { k: 2.0e5 },
        HysteresisSpec::Bilinear {
            k0: 2.0e5,
            dy: 0.01,
            k2_ratio: 0.1,
        },
        HysteresisSpec::enokida2016(),
        HysteresisSpec::Takeda {
            k0: 2.0e5,
            d1: 0.004,
            d2: 0.02,
            k2_ratio: 0.4,
            k3_ratio: 0.05,
            alpha: 0.4,
        },
        HysteresisSpec::BoucWen {
            k0: 2.0e5,
            dy: 0.01,
            alpha: 0.1,
            n: 2.0,
            beta: 0.5,
            gamma: 0.5,
            a: 1.0,
        },
    ];
    let spec = ShearBuildingSpec {
        masses: vec![1.0e4; 5],
        base: Some(storey(laws[2].clone())),
        storeys: laws.iter().cloned().map(storey).collect::<Vec<_>>()[..4].to_vec(),
        rayleigh: Some(RayleighSpec::Coefficients {
            alpha: 0.05,
            beta: 1e-4,
        }),
        interface_dof: 1,
        interface_ground_mass: 100.0,
        ground_links: vec![dss_structure::GroundLinkSpec {
            dof: 4,
            damping: 10.0,
            hysteresis: laws[4].clone(),
        }],
    };
    let matrices = spec.to_matrices();
    for (form, integ) in [
        IntegratorSpec::Cr,
        IntegratorSpec::KrAlpha { rho_inf: 0.6 },
        IntegratorSpec::CentralDifference,
        IntegratorSpec::ExplicitNewmark,
    ]
    .into_iter()
    .flat_map(|i| [("shear building", i), ("matrices", i)])
    {
        // The same structure in its shear-building and its matrix (banded) form.
        let mut s: Box<dyn RealTimeStructure> = if form == "matrices" {
            build_realtime(&matrices, &integ, 1e-3).unwrap()
        } else {
            build_realtime(&spec, &integ, 1e-3).unwrap()
        };
        let before = allocations();
        let mut peak: f64 = 0.0;
        for k in 0..5000 {
            let g = 8.0 * (k as f64 * 1e-3 * 9.0).sin();
            let f = -1.0e4 * s.interface().x;
            s.complete(g, f);
            peak = peak.max(s.storey_drifts().iter().fold(0.0, |a, b| a.max(b.abs())));
            s.advance();
        }
        s.reset();
        let after = allocations();
        assert_eq!(
            after - before,
            0,
            "{form} {integ:?} allocated {} times",
            after - before
        );
        // The laws were driven into their nonlinear range.
        assert!(peak > 0.02, "{form} {integ:?}: peak drift {peak}");
    }
}

#[test]
fn implicit_newmark_allocates_only_the_response_rows() {
    // 12 storeys of yielding laws: above the matrix form's small dense size, so both forms
    // refactor their tangent (tridiagonal, banded) in place every Newton iteration.
    let laws = [
        HysteresisSpec::Bilinear {
            k0: 2.0e5,
            dy: 0.01,
            k2_ratio: 0.1,
        },
        HysteresisSpec::enokida2016(),
        HysteresisSpec::Takeda {
            k0: 2.0e5,
            d1: 0.004,
            d2: 0.02,
            k2_ratio: 0.4,
            k3_ratio: 0.05,
            alpha: 0.4,
        },
    ];
    let spec = ShearBuildingSpec {
        masses: vec![1.0e4; 12],
        base: Some(storey(laws[0].clone())),
        storeys: (0..11).map(|j| storey(laws[j % 3].clone())).collect(),
        rayleigh: Some(RayleighSpec::Coefficients {
            alpha: 0.05,
            beta: 1e-4,
        }),
        interface_dof: 1,
        interface_ground_mass: 100.0,
        ground_links: Vec::new(),
    };
    let matrices = spec.to_matrices();
    let ground: Vec<f64> = (0..3000)
        .map(|k| 8.0 * (k as f64 * 1e-3 * 9.0).sin())
        .collect();
    for form in ["shear building", "matrices"] {
        let run = |samples: usize| {
            let before = allocations();
            let r = if form == "matrices" {
                simulate(
                    &matrices,
                    NewmarkOptions::default(),
                    1e-3,
                    &ground[..samples],
                    None,
                )
            } else {
                simulate(
                    &spec,
                    NewmarkOptions::default(),
                    1e-3,
                    &ground[..samples],
                    None,
                )
            }
            .unwrap();
            (allocations() - before, r)
        };
        let (setup, _) = run(1);
        let (all, r) = run(ground.len());
        let steps = ground.len() - 1;
        let iterations: usize = r.iterations.iter().sum();
        let peak = r.drift.iter().flatten().fold(0.0f64, |a, b| a.max(b.abs()));
        // Six rows a sample (x, v, a, drifts, element forces, hysteretic forces), nothing else.
        assert_eq!(
            all - setup,
            6 * steps,
            "{form}: {} allocations in {steps} steps ({iterations} Newton iterations)",
            all - setup
        );
        assert!(iterations > steps, "{form}: Newton iterated ({iterations})");
        assert!(peak > 0.02, "{form}: peak drift {peak}");
    }
}
