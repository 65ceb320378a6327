//! [`MatrixStructure`]: a matrix-form numerical substructure ready to be stepped, with the state
//! of its elements' hysteresis laws, shared by the explicit schemes and implicit Newmark.

use crate::banded::{BandedCholesky, SymBanded};
use crate::error::StructureError;
use crate::hysteresis::HysteresisLaw;
use crate::matrices::operators::Small;
use crate::matrices::spec::MatrixSpec;
use crate::model::max_tangent;

/// One nonlinear element: a law and a dashpot between DOF `i` and DOF `j` (or the ground).
#[derive(Debug, Clone)]
pub(crate) struct Element {
    pub i: usize,
    pub j: Option<usize>,
    pub law: HysteresisLaw,
    pub c: f64,
    /// Rayleigh's `b_K k0` of the element when the linear part's product leaves it out (see
    /// [`RayleighProduct`]; 0 otherwise): acts on the DOFs, not part of the element's force.
    pub c_rayleigh: f64,
}

impl Element {
    #[inline]
    pub(crate) fn deformation(&self, x: &[f64]) -> f64 {
        match self.j {
            Some(j) => x[self.i] - x[j],
            None => x[self.i],
        }
    }
}

/// Rayleigh damping `C = a_M M + b_K K_0` in the internal-force pass:
/// `K x + C v = K (x + b_K v) + a_M M v + b_K Σ_e k0_e u̇_e`, one sweep over the band of `K`
/// instead of one over `K` and one over `C` (the elements' share `b_K k0_e` is added with their
/// forces). Equal to the two products to round-off.
#[derive(Debug, Clone)]
pub(crate) struct RayleighProduct {
    pub a_m: f64,
    pub b_k: f64,
    /// `a_M M_jj` (a lumped mass), else empty.
    pub a_m_mass: Vec<f64>,
    /// Scratch `x + b_K v`, and `M v` for a full mass.
    pub xv: Vec<f64>,
    pub mv: Vec<f64>,
}

/// The built matrices: banded `M`, `C`, `K` (linear part), `K_0` and the largest-tangent
/// stiffness (with the elements), the effective damping (with the element dashpots), the
/// ground-load vector and the elements.
#[derive(Debug, Clone)]
pub struct MatrixStructure {
    n: usize,
    interface: usize,
    pub(crate) mass: SymBanded,
    /// `1 / M_jj` when `M` is diagonal (the explicit mass solve is then a product).
    pub(crate) inv_lumped: Option<Vec<f64>>,
    pub(crate) mass_factor: BandedCholesky,
    /// Linear stiffness `K` (without the elements).
    pub(crate) k: SymBanded,
    /// Linear damping `C` (without the element dashpots).
    pub(crate) c: SymBanded,
    /// `C` + the element dashpots.
    pub(crate) c_total: SymBanded,
    /// `K` + the elements' initial stiffnesses.
    pub(crate) k0: SymBanded,
    /// `K` + the elements' largest tangent stiffnesses (stability checks).
    pub(crate) k_max: SymBanded,
    pub(crate) ground_load: Vec<f64>,
    pub(crate) elements: Vec<Element>,
    /// Largest ratio of an element's largest to initial tangent (1 without stiffening laws).
    pub(crate) stiffening: f64,
    /// Rayleigh damping fused into the product with `K` (banded path only).
    pub(crate) rayleigh: Option<RayleighProduct>,
    /// Dense copies of `K`, `C` (and a full `M` with its inverse) for a small model (n ≤
    /// [`crate::matrices::SMALL_MAX_DOFS`]): its products and solves take the dense path.
    pub(crate) small: Option<Small>,
}

impl MatrixStructure {
    /// Build from a spec (validated here).
    pub fn from_spec(spec: &MatrixSpec) -> Result<Self, StructureError> {
        let a = spec.assemble()?;
        let n = a.m.n;
        let mut w = a.m.bandwidth().max(a.k.bandwidth()).max(a.c.bandwidth());
        for e in &spec.elements {
            if let (i, Some(j)) = e.ends() {
                w = w.max(i.abs_diff(j));
            }
        }
        // The mass keeps its own bandwidth (0 when lumped: its products are then scalings).
        let mass = a.m.to_banded(0);
        let k = a.k.to_banded(w);
        let c = a.c.to_banded(w);
        let mut c_total = c.clone();
        let mut k0 = k.clone();
        let mut k_max = k.clone();
        let mut elements = Vec::with_capacity(spec.elements.len());
        let mut stiffening: f64 = 1.0;
        for (q, e) in spec.elements.iter().enumerate() {
            let (i, j) = e.ends();
            let kk = e.hysteresis.initial_stiffness();
            let km = max_tangent(&e.hysteresis);
            if kk > 0.0 {
                stiffening = stiffening.max(km / kk);
            }
            c_total.add_element(i, j, e.damping);
            k0.add_element(i, j, kk);
            k_max.add_element(i, j, km);
            elements.push(Element {
                i,
                j,
                law: e
                    .hysteresis
                    .try_build_law()
                    .map_err(|err| err.prefixed(&format!("elements[{q}].hysteresis")))?,
                c: e.damping,
                c_rayleigh: 0.0,
            });
        }
        let mass_factor = mass
            .cholesky()
            .ok_or_else(|| StructureError::invalid("mass", "must be positive definite"))?;
        let inv_lumped: Option<Vec<f64>> = mass
            .is_diagonal()
            .then(|| mass.diagonal().iter().map(|m| 1.0 / m).collect());
        let small = Small::new(&k, &c, &mass, &mass_factor, inv_lumped.is_some());
        let rayleigh = match (a.rayleigh, &small) {
            (Some((a_m, b_k)), None) => {
                for (e, s) in elements.iter_mut().zip(&spec.elements) {
                    e.c_rayleigh = b_k * s.hysteresis.initial_stiffness();
                }
                Some(RayleighProduct {
                    a_m,
                    b_k,
                    a_m_mass: match &inv_lumped {
                        Some(_) => mass.diagonal().iter().map(|m| a_m * m).collect(),
                        None => Vec::new(),
                    },
                    xv: vec![0.0; n],
                    mv: if inv_lumped.is_some() {
                        Vec::new()
                    } else {
                        vec![0.0; n]
                    },
                })
            }
            _ => None,
        };
        Ok(MatrixStructure {
            n,
            interface: spec.interface_dof,
            mass,
            inv_lumped,
            mass_factor,
            k,
            c,
            c_total,
            k0,
            k_max,
            ground_load: a.ground,
            elements,
            stiffening,
            rayleigh,
            small,
        })
    }

    /// Number of DOFs.
    pub fn dofs(&self) -> usize {
        self.n
    }

    /// Interface DOF.
    pub fn interface(&self) -> usize {
        self.interface
    }

    /// Number of nonlinear elements.
    pub fn elements(&self) -> usize {
        self.elements.len()
    }

    /// Half-bandwidth of the matrices.
    pub fn bandwidth(&self) -> usize {
        self.k0.bandwidth()
    }

    /// `out = M⁻¹ b` in place.
    #[inline]
    pub(crate) fn mass_solve(&self, b: &mut [f64]) {
        match &self.inv_lumped {
            Some(im) => {
                for (bj, ij) in b.iter_mut().zip(im) {
                    *bj *= ij;
                }
            }
            None => match &self.small {
                Some(Small {
                    m: Some((_, inv)), ..
                }) => inv.apply_in_place(b),
                _ => self.mass_factor.solve_in_place(b),
            },
        }
    }

    /// Highest natural frequency (rad/s) of `(M, K_max)`: dense eigenvalues up to
    /// [`DENSE_EIGEN_MAX`] DOFs, above by power iteration on `M⁻¹ K_max` (an estimate from
    /// below, raised by 1 % as a margin).
    pub(crate) fn omega_max(&self, k: &SymBanded) -> Result<f64, StructureError> {
        if self.n <= DENSE_EIGEN_MAX {
            let (w, _) =
                crate::linear_model::generalized_eigen(&self.mass.to_dense(), &k.to_dense())?;
            return Ok(w.into_iter().fold(0.0, f64::max));
        }
        let mut x: Vec<f64> = (0..self.n)
            .map(|j| 1.0 + 0.37 * ((j * 7919) % 101) as f64 / 101.0)
            .collect();
        let mut y = vec![0.0; self.n];
        let mut lam = 0.0;
        for _ in 0..POWER_ITERATIONS {
            k.matvec(&x, &mut y);
            self.mass_solve(&mut y);
            let norm = y.iter().map(|v| v * v).sum::<f64>().sqrt();
            let xn = x.iter().map(|v| v * v).sum::<f64>().sqrt();
            if !(norm.is_finite() && norm > 0.0) {
                break;
            }
            lam = norm / xn;
            for (xj, yj) in x.iter_mut().zip(&y) {
                *xj = yj / norm;
            }
        }
        Ok(1.01 * lam.sqrt())
    }
}

/// Largest size for the dense eigenvalue problem of the stability checks.
pub(crate) const DENSE_EIGEN_MAX: usize = 400;
/// Power iterations of the stability checks above [`DENSE_EIGEN_MAX`] DOFs.
const POWER_ITERATIONS: usize = 300;
