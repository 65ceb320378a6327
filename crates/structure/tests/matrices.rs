//! Matrix-form numerical substructures: a shear building written as matrices gives the shear
//! building's own response (every scheme, implicit Newmark); a full-matrix linear structure
//! follows its modal closed form; bad descriptions are refused naming the key.

use dss_structure::{
    HysteresisSpec, IntegratorSpec, MatrixInput, MatrixSpec, NewmarkOptions, NumericalSpec,
    PhysicalSpec, RayleighSpec, ShearBuildingSpec, StoreySpec, StructureSpec, build_realtime,
    simulate,
};

fn ground(n: usize, dt: f64) -> Vec<f64> {
    (0..n)
        .map(|k| {
            let t = k as f64 * dt;
            2.5 * (7.0 * t).sin() * (1.0 - (-t).exp()) + 1.2 * (19.0 * t).sin()
        })
        .collect()
}

/// A 4-storey building with a base storey, nonlinear storeys, Rayleigh damping and a ground link.
fn building() -> ShearBuildingSpec {
    let storey = |k0: f64, law: u8| StoreySpec {
        damping: 800.0,
        hysteresis: match law {
            0 => HysteresisSpec::Bilinear {
                k0,
                dy: 0.004,
                k2_ratio: 0.1,
            },
            1 => HysteresisSpec::Trilinear {
                k0,
                d1: 0.003,
                d2: 0.008,
                k2_ratio: 0.5,
                k3_ratio: 0.1,
            },
            _ => HysteresisSpec::Linear { k: k0 },
        },
    };
    ShearBuildingSpec {
        masses: vec![8000.0, 7000.0, 6000.0, 5000.0],
        base: Some(storey(9e6, 0)),
        storeys: vec![storey(7e6, 1), storey(5e6, 2), storey(4e6, 0)],
        rayleigh: Some(RayleighSpec::Coefficients {
            alpha: 0.3,
            beta: 1e-3,
        }),
        interface_dof: 1,
        interface_ground_mass: 50.0,
        ground_links: vec![dss_structure::GroundLinkSpec {
            dof: 3,
            damping: 100.0,
            hysteresis: HysteresisSpec::Linear { k: 1e5 },
        }],
    }
}

fn max_diff(a: &[Vec<f64>], b: &[Vec<f64>]) -> f64 {
    a.iter()
        .zip(b)
        .flat_map(|(r, s)| r.iter().zip(s).map(|(x, y)| (x - y).abs()))
        .fold(0.0, f64::max)
}

fn max_abs(a: &[Vec<f64>]) -> f64 {
    a.iter().flatten().fold(0.0_f64, |m, x| m.max(x.abs()))
}

#[test]
fn a_shear_building_as_matrices_responds_as_the_shear_building() {
    let sb = building();
    let mx = sb.to_matrices();
    let dt = 1e-3;
    let acc = ground(3000, dt);
    let force: Vec<f64> = (0..acc.len())
        .map(|k| 4e3 * (11.0 * k as f64 * dt).sin())
        .collect();
    for integ in [
        IntegratorSpec::Cr,
        IntegratorSpec::KrAlpha { rho_inf: 0.6 },
        IntegratorSpec::CentralDifference,
        IntegratorSpec::ExplicitNewmark,
    ] {
        let a = simulate(&sb, integ, dt, &acc, Some(&force)).unwrap();
        let b = simulate(&mx, integ, dt, &acc, Some(&force)).unwrap();
        let scale = max_abs(&a.x);
        assert!(
            scale > 0.005,
            "{}: the building must yield ({scale})",
            integ.name()
        );
        let d = max_diff(&a.x, &b.x);
        assert!(
            d < 1e-10 * scale,
            "{}: displacements differ by {d:e}",
            integ.name()
        );
        let d = max_diff(&a.a, &b.a);
        assert!(
            d < 1e-9 * max_abs(&a.a),
            "{}: accelerations differ by {d:e}",
            integ.name()
        );
        let d = max_diff(&a.drift, &b.drift);
        assert!(
            d < 1e-10 * scale,
            "{}: drifts differ by {d:e}",
            integ.name()
        );
        let d = max_diff(&a.hysteretic_force, &b.hysteretic_force);
        assert!(
            d < 1e-8 * max_abs(&a.hysteretic_force),
            "{}: hysteretic forces differ by {d:e}",
            integ.name()
        );
    }
    let opts = NewmarkOptions::default();
    let a = simulate(&sb, opts, dt, &acc, Some(&force)).unwrap();
    let b = simulate(&mx, opts, dt, &acc, Some(&force)).unwrap();
    let d = max_diff(&a.x, &b.x);
    assert!(
        d < 1e-8 * max_abs(&a.x),
        "implicit Newmark differs by {d:e}"
    );
}

#[test]
fn the_emulated_structure_and_the_linearisation_agree_with_the_shear_building() {
    let sb = building();
    let mx = sb.to_matrices();
    let la = sb.try_linearize().unwrap();
    let lb = mx.try_linearize().unwrap();
    assert!((la.m - lb.m).abs().max() < 1e-9);
    assert!((la.k - lb.k).abs().max() < 1e-6);
    assert!((la.c.clone() - lb.c).abs().max() < 1e-9 * la.c.abs().max());
    assert!((la.ground - lb.ground).abs().max() < 1e-9);
    let phys = PhysicalSpec::enokida2016();
    let ea = sb.emulated(&phys);
    let eb = mx.emulated(&phys).unwrap();
    let dt = 1e-3;
    let acc = ground(2000, dt);
    let a = simulate(&ea, NewmarkOptions::default(), dt, &acc, None).unwrap();
    let b = simulate(&eb, NewmarkOptions::default(), dt, &acc, None).unwrap();
    let d = max_diff(&a.x, &b.x);
    assert!(
        d < 1e-8 * max_abs(&a.x),
        "emulated responses differ by {d:e}"
    );
}

/// A 3-DOF structure with full M, C and K (C from modal ratios), free vibration from an initial
/// displacement: the exact solution is the sum of the damped modes. CR with a small step is
/// second-order accurate.
#[test]
fn a_full_matrix_structure_follows_its_modal_solution() {
    let m = vec![
        vec![2.0, 0.3, 0.0],
        vec![0.3, 1.5, 0.2],
        vec![0.0, 0.2, 1.0],
    ];
    let k = vec![
        vec![600.0, -250.0, 20.0],
        vec![-250.0, 450.0, -180.0],
        vec![20.0, -180.0, 200.0],
    ];
    let zeta = 0.03;
    let spec = MatrixSpec {
        mass: MatrixInput::Rows(m.clone()),
        stiffness: MatrixInput::Rows(k.clone()),
        damping: None,
        rayleigh: None,
        modal_damping: Some(vec![zeta]),
        influence: None,
        interface_dof: 1,
        interface_ground_mass: 0.0,
        elements: Vec::new(),
    };
    // Modal solution with nalgebra (independent of the banded solver).
    let md = nalgebra::DMatrix::from_fn(3, 3, |i, j| m[i][j]);
    let kd = nalgebra::DMatrix::from_fn(3, 3, |i, j| k[i][j]);
    let l = md.clone().cholesky().unwrap().l();
    let li = l.try_inverse().unwrap();
    let se = nalgebra::SymmetricEigen::new(&li * &kd * li.transpose());
    let phi = li.transpose() * se.eigenvectors;
    let x0 = nalgebra::DVector::from_vec(vec![0.01, -0.005, 0.02]);
    let q0 = phi.transpose() * &md * &x0;
    let exact = |t: f64| {
        let mut x = nalgebra::DVector::zeros(3);
        for r in 0..3 {
            let w = se.eigenvalues[r].sqrt();
            let wd = w * (1.0 - zeta * zeta).sqrt();
            let q =
                q0[r] * (-zeta * w * t).exp() * ((wd * t).cos() + zeta * w / wd * (wd * t).sin());
            x += phi.column(r) * q;
        }
        x
    };
    let dt = 2e-4;
    let steps = 10_000;
    let acc = vec![0.0; steps];
    for integ in [IntegratorSpec::Cr, IntegratorSpec::CentralDifference] {
        let r = spec
            .simulate_partial_from(
                integ.into(),
                dt,
                &acc,
                None,
                x0.as_slice(),
                &[0.0, 0.0, 0.0],
            )
            .unwrap();
        assert!(r.failure.is_none());
        let mut err: f64 = 0.0;
        for (kk, xk) in r.response.x.iter().enumerate() {
            let e = exact(kk as f64 * dt);
            for j in 0..3 {
                err = err.max((xk[j] - e[j]).abs());
            }
        }
        // CR from a state with nonzero acceleration keeps an O(Δt) error (see `Cr`: 0.15 % of
        // the amplitude here); the central difference is second order.
        let tol = match integ {
            IntegratorSpec::Cr => 2.5e-3,
            _ => 5e-5,
        };
        eprintln!("{}: max error {err:e}", integ.name());
        assert!(err < tol * 0.02, "{}: error {err:e}", integ.name());
    }
}

#[test]
fn bad_matrices_are_refused_naming_the_key() {
    let base = || MatrixSpec {
        mass: MatrixInput::Diagonal(vec![1.0, 1.0]),
        stiffness: MatrixInput::Rows(vec![vec![2.0, -1.0], vec![-1.0, 1.0]]),
        damping: None,
        rayleigh: None,
        modal_damping: None,
        influence: None,
        interface_dof: 0,
        interface_ground_mass: 0.0,
        elements: Vec::new(),
    };
    let err = |s: MatrixSpec| s.validate().unwrap_err().to_string();
    let mut s = base();
    s.stiffness = MatrixInput::Rows(vec![vec![2.0, -1.0], vec![-1.5, 1.0]]);
    assert!(err(s).starts_with("stiffness: must be symmetric"));
    let mut s = base();
    s.stiffness = MatrixInput::Rows(vec![vec![1.0, -2.0], vec![-2.0, 1.0]]);
    assert!(err(s).starts_with("stiffness: must be symmetric positive semi-definite"));
    let mut s = base();
    s.mass = MatrixInput::Diagonal(vec![1.0, 0.0]);
    assert!(err(s).starts_with("mass: must be positive definite"));
    let mut s = base();
    s.mass = MatrixInput::Diagonal(vec![1.0, 1.0, 1.0]);
    assert!(err(s).starts_with("stiffness: is 2x2, but the mass matrix is 3x3"));
    let mut s = base();
    s.interface_dof = 2;
    assert!(err(s).starts_with("interface_dof: must be a DOF index below 2"));
    let mut s = base();
    s.elements = vec![dss_structure::ElementSpec {
        dofs: vec![0, 5],
        damping: 0.0,
        hysteresis: HysteresisSpec::Linear { k: 1.0 },
    }];
    assert!(err(s).starts_with("elements[0].dofs: DOF 5 is out of range"));
    let mut s = base();
    s.damping = Some(MatrixInput::Diagonal(vec![1.0, 1.0]));
    s.modal_damping = Some(vec![0.05]);
    assert!(err(s).starts_with("modal_damping: give one of"));
    let mut s = base();
    s.influence = Some(vec![1.0]);
    assert!(err(s).starts_with("influence: expected 2 entries"));
}

#[test]
fn numerical_spec_reads_either_form_from_toml() {
    let m: NumericalSpec = toml::from_str(
        r#"
        mass = [1000.0, 1000.0]
        stiffness = [[2e6, -1e6], [-1e6, 1e6]]
        modal_damping = [0.05]
        interface_dof = 0
        elements = [{ dofs = [1, 0], hysteresis = { model = "bilinear", k0 = 1e5, dy = 0.01, k2_ratio = 0.1 } }]
        "#,
    )
    .unwrap();
    assert!(matches!(m, NumericalSpec::Matrices(_)));
    assert_eq!(m.dofs(), 2);
    assert_eq!(m.storey_count(), 1);
    assert!(build_realtime(&m, &IntegratorSpec::Cr, 1e-3).is_ok());
    let s: NumericalSpec = toml::from_str(
        r#"
        masses = [1000.0]
        storeys = []
        interface_dof = 0
        "#,
    )
    .unwrap();
    assert!(matches!(s, NumericalSpec::ShearBuilding(_)));
    let e = toml::from_str::<NumericalSpec>(
        r#"
        masses = [1000.0]
        stiffness = [[1.0]]
        mass = [1.0]
        interface_dof = 0
        "#,
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("`masses` belongs to a shear building"), "{e}");
    let e = toml::from_str::<NumericalSpec>("mass = [1.0]\ninterface_dof = 0\n")
        .unwrap_err()
        .to_string();
    assert!(e.contains("missing field `stiffness`"), "{e}");
}

#[test]
fn central_difference_refuses_a_step_beyond_its_limit() {
    let spec = MatrixSpec {
        mass: MatrixInput::Diagonal(vec![1.0, 1.0]),
        stiffness: MatrixInput::Rows(vec![vec![2e6, -1e6], vec![-1e6, 1e6]]),
        damping: None,
        rayleigh: None,
        modal_damping: None,
        influence: None,
        interface_dof: 0,
        interface_ground_mass: 0.0,
        elements: Vec::new(),
    };
    // ω_max² = (3 + √5)/2 · 1e6.
    let w = ((3.0 + 5f64.sqrt()) / 2.0 * 1e6).sqrt();
    assert!(build_realtime(&spec, &IntegratorSpec::CentralDifference, 1.99 / w).is_ok());
    let e = build_realtime(&spec, &IntegratorSpec::ExplicitNewmark, 2.01 / w)
        .err()
        .unwrap()
        .to_string();
    assert!(e.contains("omega_max * dt <= 2"), "{e}");
    assert!(build_realtime(&spec, &IntegratorSpec::Cr, 10.0 / w).is_ok());
}
