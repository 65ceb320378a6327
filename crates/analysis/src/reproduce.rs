//! `dss reproduce`: the reference paper's four substructured tests (LSC and NLSC, with accurate and
//! with ten-times-poor estimates of the physical substructure) plus HS as a baseline, on the virtual
//! rig with the paper's parameters, side by side with the paper's results (section 2.3, Figs. 5–8).
//!
//! The descriptions are the repository's `examples/enokida2016.toml` and
//! `examples/enokida2016-poor.toml`, compiled in. With a ground-motion record (the paper drives its
//! tests with the JMA Kobe N-S record scaled to 30 %) every test runs on it; otherwise on the
//! built-in synthetic motion.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use dss::config::Scheme;

use crate::loops::SchemeKind;
use crate::models::Linearisation;
use crate::stability::{self, SchemeStability, StabilityOptions};
use dss::simulation::{Simulation, Summary};
use dss::{DssError, LinearVerdict, TestConfig};
use dss_motion::GroundMotionSpec;

/// The accurate-estimates description (compiled in).
pub const ACCURATE: &str = include_str!("../../../examples/enokida2016.toml");
/// The poor-estimates description (compiled in).
pub const POOR: &str = include_str!("../../../examples/enokida2016-poor.toml");

/// One of the reproduced tests.
#[derive(Debug, Clone, Copy)]
pub struct Case {
    /// Key in `results.json`.
    pub name: &'static str,
    /// The scheme.
    pub scheme: Scheme,
    /// Poor estimates (c_p, k_p ten times too large).
    pub poor: bool,
    /// The paper's figure.
    pub figure: &'static str,
    /// What the paper reports.
    pub paper: &'static str,
    /// The paper's verdict: stable?
    pub paper_stable: bool,
    /// The paper's max |e| (mm), where it gives one.
    pub paper_max_error_mm: Option<f64>,
}

/// The five tests, in report order.
pub const CASES: [Case; 5] = [
    Case {
        name: "lsc-accurate",
        scheme: Scheme::Lsc,
        poor: false,
        figure: "Fig. 5",
        paper: "stable, max \\|e\\| = 1.2 mm",
        paper_stable: true,
        paper_max_error_mm: Some(1.2),
    },
    Case {
        name: "nlsc-accurate",
        scheme: Scheme::Nlsc,
        poor: false,
        figure: "Fig. 6",
        paper: "stable, max \\|e\\| = 0.5 mm",
        paper_stable: true,
        paper_max_error_mm: Some(0.5),
    },
    Case {
        name: "lsc-poor",
        scheme: Scheme::Lsc,
        poor: true,
        figure: "Fig. 7",
        paper: "unstable",
        paper_stable: false,
        paper_max_error_mm: None,
    },
    Case {
        name: "nlsc-poor",
        scheme: Scheme::Nlsc,
        poor: true,
        figure: "Fig. 8",
        paper: "stable, good responses",
        paper_stable: true,
        paper_max_error_mm: None,
    },
    Case {
        name: "hs",
        scheme: Scheme::Hs,
        poor: false,
        figure: "§1 (not tested)",
        paper: "unstable: τ = 6 ms > 2ζ_p/ω_p ≈ 2.2 ms",
        paper_stable: false,
        paper_max_error_mm: None,
    },
];

/// Options of a reproduction.
#[derive(Debug, Clone, Default)]
pub struct ReproduceOptions {
    /// A ground-motion record for every test (None: the built-in synthetic motion).
    pub ground_motion: Option<GroundMotionSpec>,
    /// Extra `--set` overrides applied to every test.
    pub overrides: Vec<String>,
}

/// The five finished tests.
#[derive(Debug)]
pub struct Reproduction {
    /// Results by test name, in [`CASES`] order.
    pub runs: Vec<(Case, Simulation)>,
    /// The linear analysis of each case ([`crate::stability`]), in the same order.
    pub linear: Vec<CaseAnalysis>,
}

/// The linear analysis behind one reproduced test.
#[derive(Debug, Clone)]
pub struct CaseAnalysis {
    /// The case.
    pub name: &'static str,
    /// The scheme's loop with the elastic (initial-stiffness) storey.
    pub elastic: SchemeStability,
    /// The same with the storey's tangent halved (the trilinear's second branch), for the DSS
    /// schemes.
    pub softened: Option<SchemeStability>,
    /// For HS when its nonlinear virtual test stayed bounded although the linear loop is unstable:
    /// the same virtual test with the storey made linear (its initial stiffness).
    pub linear_storey_test: Option<Summary>,
}

/// Linear analysis options of the reproduction: the exact-delay analysis and the sampled loop (whose
/// verdict and critical delay are the headline), without the Padé loop's critical-delay search.
fn analysis_options(kind: SchemeKind, numerical_stiffness: f64) -> StabilityOptions {
    StabilityOptions {
        schemes: Some(vec![kind]),
        critical_delays: false,
        linearisation: Linearisation {
            numerical_stiffness,
            specimen_stiffness: 1.0,
        },
        ..StabilityOptions::default()
    }
}

/// The loop of the configured scheme (HS with its compensation where one is configured).
pub fn configured_kind(cfg: &TestConfig) -> SchemeKind {
    let hs = &cfg.controller.hs;
    match cfg.controller.scheme {
        Scheme::Hs if hs.order > 0 || hs.inverse_actuator.is_some() => SchemeKind::HsCompensated,
        Scheme::Hs => SchemeKind::Hs,
        Scheme::Lsc => SchemeKind::Lsc,
        Scheme::Nlsc => SchemeKind::nlsc(cfg.controller.nlsc_form),
    }
}

/// The linear verdict beside a test's outcome, from a scheme's analysis (its headline `stable`
/// and `tau_cr_s`) at the configured delay `delay_s`.
pub fn linear_verdict(a: &SchemeStability, delay_s: f64) -> LinearVerdict {
    LinearVerdict {
        stable: a.stable,
        tau_cr_s: a.tau_cr_s,
        delay_s,
        analysis: "dss analyze stability of the configured scheme, substructures linearised on \
                   their initial stiffnesses"
            .to_string(),
    }
}

/// The linear verdict of the configured scheme's loop (initial stiffnesses), at the cost of one
/// scheme's analysis without the Padé and sampled critical-delay searches.
pub fn analyse_linear(cfg: &TestConfig) -> Result<LinearVerdict, DssError> {
    let r = stability::analyse(cfg, &analysis_options(configured_kind(cfg), 1.0))
        .map_err(|e| DssError::Other(format!("linear analysis: {e}")))?;
    let a = r
        .schemes
        .first()
        .ok_or_else(|| DssError::Other("linear analysis: no scheme analysed".to_string()))?;
    Ok(linear_verdict(a, cfg.rig.delay))
}

fn analyse_case(case: &Case, sim: &Simulation) -> Result<CaseAnalysis, DssError> {
    let cfg = &sim.config;
    let kind = configured_kind(cfg);
    let one = |k: f64| -> Result<SchemeStability, DssError> {
        let r = stability::analyse(cfg, &analysis_options(kind, k))
            .map_err(|e| DssError::Other(format!("linear analysis of {}: {e}", case.name)))?;
        r.schemes
            .into_iter()
            .next()
            .ok_or_else(|| DssError::Other(format!("no linear analysis of {}", case.name)))
    };
    let elastic = one(1.0)?;
    let softened = match case.scheme {
        Scheme::Hs => None,
        _ => Some(one(0.5)?),
    };
    let linear_storey_test =
        if case.scheme == Scheme::Hs && sim.summary.outcome.is_completed() && !elastic.stable {
            let mut c = cfg.clone();
            let linear = |h: &mut dss_structure::HysteresisSpec| {
                *h = dss_structure::HysteresisSpec::Linear {
                    k: h.initial_stiffness(),
                };
            };
            match &mut c.numerical {
                dss_structure::NumericalSpec::ShearBuilding(sb) => {
                    sb.storeys
                        .iter_mut()
                        .for_each(|st| linear(&mut st.hysteresis));
                }
                n @ dss_structure::NumericalSpec::Matrices(_) => {
                    n.laws_mut().into_iter().for_each(linear);
                }
            }
            c.reference.enabled = false;
            Some(dss::simulate(&c, &mut |_, _| {})?.summary)
        } else {
            None
        };
    Ok(CaseAnalysis {
        name: case.name,
        elastic,
        softened,
        linear_storey_test,
    })
}

fn fmt_pole(p: Option<&num_complex::Complex64>) -> String {
    p.map_or("—".to_string(), |z| crate::stability::fmt_c(*z))
}

fn linear_sentence(a: &SchemeStability) -> String {
    let dom = a.poles.iter().find(|p| p.im >= 0.0);
    let head = a.verdict();
    let c = &a.continuous;
    let stable = |b: bool| if b { "stable" } else { "unstable" };
    match &a.sampled {
        Some(s) => format!(
            "{} as sampled (spectral radius {:.6}{}), {}; the continuous idealisation {} \
             (dominant pole {}), {}",
            stable(a.stable),
            s.spectral_radius,
            if s.bounded && !s.stable {
                ", marginal"
            } else {
                ""
            },
            head.tau_cr_text(),
            stable(c.stable),
            fmt_pole(dom),
            c.tau_cr_text()
        ),
        None => format!(
            "{} (continuous loop, dominant pole {}), {}",
            stable(c.stable),
            fmt_pole(dom),
            c.tau_cr_text()
        ),
    }
}

/// What the paper calls stable: the test completed and its loop is not linearly unstable.
fn virtual_stable(s: &Summary) -> bool {
    s.outcome.is_completed() && s.linear.as_ref().is_none_or(|l| l.stable)
}

/// The description of one case.
pub fn case_config(case: &Case, opts: &ReproduceOptions) -> Result<TestConfig, DssError> {
    let (text, origin) = if case.poor {
        (POOR, "examples/enokida2016-poor.toml")
    } else {
        (ACCURATE, "examples/enokida2016.toml")
    };
    let mut overrides = vec![format!("controller.scheme={}", case.scheme.name())];
    overrides.extend(opts.overrides.iter().cloned());
    let mut cfg = TestConfig::from_toml(text, origin, Path::new("."), &overrides)?;
    if let Some(g) = &opts.ground_motion {
        cfg.ground_motion = g.clone();
    }
    Ok(cfg)
}

/// Run the five tests (in parallel); `progress(done, total)` after each.
pub fn reproduce(
    opts: &ReproduceOptions,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<Reproduction, DssError> {
    let configs: Vec<(Case, TestConfig)> = CASES
        .iter()
        .map(|c| case_config(c, opts).map(|cfg| (*c, cfg)))
        .collect::<Result<_, _>>()?;
    let done = std::sync::atomic::AtomicUsize::new(0);
    let results: Vec<Result<(Case, Simulation), DssError>> = std::thread::scope(|s| {
        let handles: Vec<_> = configs
            .iter()
            .map(|(case, cfg)| {
                let done = &done;
                s.spawn(move || {
                    let r = dss::simulate(cfg, &mut |_, _| {}).map(|sim| (*case, sim));
                    let n = done.fetch_add(1, std::sync::atomic::Ordering::SeqCst) + 1;
                    progress(n, CASES.len());
                    r
                })
            })
            .collect();
        handles
            .into_iter()
            .map(|h| {
                h.join()
                    .unwrap_or_else(|_| Err(DssError::Other("a test thread panicked".to_string())))
            })
            .collect()
    });
    let mut runs = results.into_iter().collect::<Result<Vec<_>, _>>()?;
    let linear = runs
        .iter()
        .map(|(c, sim)| analyse_case(c, sim))
        .collect::<Result<Vec<_>, _>>()?;
    for ((_, sim), a) in runs.iter_mut().zip(&linear) {
        let delay = sim.config.rig.delay;
        sim.summary.set_linear(linear_verdict(&a.elastic, delay));
    }
    Ok(Reproduction { runs, linear })
}

impl Reproduction {
    /// `results.json`: an object keyed by test name, each a `summary.json`.
    pub fn results_json(&self) -> serde_json::Value {
        let map: BTreeMap<&str, &Summary> = self
            .runs
            .iter()
            .map(|(c, s)| (c.name, &s.summary))
            .collect();
        serde_json::to_value(map).unwrap_or(serde_json::Value::Null)
    }

    /// A run by name.
    pub fn get(&self, name: &str) -> Option<&Simulation> {
        self.runs
            .iter()
            .find(|(c, _)| c.name == name)
            .map(|(_, s)| s)
    }

    /// Write `results.json`, `report.md` and the figures (`<test>-time-history.png` …) to `dir`.
    pub fn write(&self, dir: &Path, figures: bool) -> Result<Vec<PathBuf>, DssError> {
        dss::output::ensure_dir(dir)?;
        let mut files = Vec::new();
        let p = dir.join("results.json");
        let text = serde_json::to_string_pretty(&self.results_json())
            .map_err(|e| DssError::Other(e.to_string()))?;
        std::fs::write(&p, text + "\n").map_err(|source| DssError::Io {
            path: p.display().to_string(),
            source,
        })?;
        files.push(p);
        if figures {
            for (case, sim) in &self.runs {
                files.extend(dss::output::write_figures(
                    sim,
                    dir,
                    &format!("{}-", case.name),
                )?);
            }
        }
        let p = dir.join("report.md");
        std::fs::write(&p, self.report(figures)).map_err(|source| DssError::Io {
            path: p.display().to_string(),
            source,
        })?;
        files.push(p);
        Ok(files)
    }

    /// The interactive report (`report.html`, [`dss_plot::html`]): the text report's tables and
    /// explanations, then every test's time histories and hysteresis loops (beside the
    /// monolithic reference), zoomable.
    pub fn html_report(&self) -> dss_plot::html::Report {
        use dss_plot::html::{Report, Section};
        let mut r = Report::new("Reproduction of Enokida, Stoten & Kajiwara (2016)");
        r.sections.push(Section::Markdown(self.report(false)));
        for (case, sim) in &self.runs {
            r.sections
                .push(Section::Heading(format!("{} ({})", case.name, case.figure)));
            r.sections
                .push(Section::Figure(dss::output::time_history_figure(sim)));
            r.sections
                .push(Section::Figure(dss::output::hysteresis_figure(sim)));
        }
        r
    }

    /// The Markdown report: the table side by side with the paper, and the explanations.
    pub fn report(&self, figures: bool) -> String {
        let mut r = String::new();
        let motion = self
            .runs
            .first()
            .map(|(_, s)| {
                format!(
                    "{} (peak {:.3} m/s², {:.1} s at {} s)",
                    s.summary.ground_motion.name,
                    s.summary.ground_motion.pga_m_s2,
                    s.summary.ground_motion.duration_s,
                    s.summary.ground_motion.dt_s
                )
            })
            .unwrap_or_default();
        let _ = writeln!(
            r,
            "# Reproduction of Enokida, Stoten & Kajiwara (2016)\n\n\
             Virtual rig with the paper's identified parameters (first-order actuator a = 75 1/s, \
             pure delay τ = 6 ms, bearing m_p = 114.3 kg, c_p = 354.6 N·s/m, k_p = 158.4 kN/m, \
             16-bit sensors with noise), numerical substructure m_0n = 9885 kg, m_1n = 10000 kg with \
             the trilinear first storey, CR integration at 1 ms; designs from c = 364 N·s/m and \
             k = 160 kN/m (the values behind the paper's printed eq. 18; ten times c_p and k_p for \
             the poor estimates, eq. 19).\n\nGround motion: {motion}.\n"
        );
        let _ = writeln!(
            r,
            "| test | paper | dss verdict | max \\|e\\| (mm) | J1 (ms) | J2 (%) | J3 (%) | peak x_n (mm) | max \\|x_n − x_ref\\| (mm) | agrees |\n\
             |---|---|---|---|---|---|---|---|---|---|"
        );
        for (case, sim) in &self.runs {
            let s = &sim.summary;
            let verdict = dss::simulation::verdict_text(s);
            let verdict = match s.outcome.stopped_at_s() {
                Some(_) => s.outcome.headline().to_lowercase(),
                None => verdict,
            };
            let agrees = virtual_stable(s) == case.paper_stable;
            let _ = writeln!(
                r,
                "| {} ({}) | {} | {} | {:.3} | {:.2} | {:.2} | {:.2} | {:.1} | {} | {} |",
                case.name,
                case.figure,
                case.paper,
                verdict,
                1e3 * s.max_abs_error_m,
                s.J1_ms,
                s.J2_percent,
                s.J3_percent,
                1e3 * s.peak_x_n_m,
                s.max_abs_error_vs_reference_m
                    .map_or("—".to_string(), |v| format!("{:.3}", 1e3 * v)),
                if agrees { "yes" } else { "**no**" }
            );
        }
        let _ = writeln!(r, "\n## Notes\n");
        for (case, sim) in &self.runs {
            let s = &sim.summary;
            let _ = writeln!(r, "**{}**: {}", case.name, self.note(case, s));
            if let Some(a) = self.linear.iter().find(|a| a.name == case.name) {
                let _ = writeln!(r, "\n{}", self.linear_note(case, s, a));
            }
            let _ = writeln!(r);
        }
        if figures {
            let _ = writeln!(r, "## Figures\n");
            for (case, _) in &self.runs {
                let _ = writeln!(
                    r,
                    "- {} ({}): `{n}-time-history.png`, `{n}-hysteresis.png`",
                    case.name,
                    case.figure,
                    n = case.name
                );
            }
        }
        r
    }

    /// What the linear analysis (`dss analyze stability`) says about a case, and how it explains
    /// the virtual outcome where that differs from the paper or needs explaining.
    fn linear_note(&self, case: &Case, s: &Summary, a: &CaseAnalysis) -> String {
        let mut out = format!(
            "*Linear analysis* (true substructures, elastic storey): {}.",
            linear_sentence(&a.elastic)
        );
        if let Some(soft) = &a.softened {
            let _ = write!(
                out,
                " With the storey's tangent halved (the trilinear's second branch, beyond 15 mm of \
                 drift): {}.",
                linear_sentence(soft)
            );
            if case.scheme == Scheme::Lsc && case.poor && a.elastic.stable && !soft.stable {
                out.push_str(
                    " The poor estimates leave the LSC loop no margin for the storey's softening: \
                     while the storey stays elastic the test runs, once it yields the loop has \
                     unstable poles and the error grows — the failure of the paper's Fig. 7 and of \
                     this virtual test.",
                );
            } else if soft.stable && a.elastic.stable && s.outcome.is_completed() {
                out.push_str(" Stable on both branches, as the test is.");
            }
        }
        if case.scheme == Scheme::Hs {
            if let (Some(p), Some(x)) = (a.elastic.tau_cr_pure_delay_s, a.elastic.tau_cr_approx_s) {
                let _ = write!(
                    out,
                    " With the transfer system a pure delay (a → ∞) τ_cr = {:.2} ms for this 2-DOF \
                     loop, against the approximation 2ζ_p/ω_p = {:.2} ms; the rig's τ = {:.1} ms \
                     and its lag 1/a make HS unstable.",
                    1e3 * p,
                    1e3 * x,
                    1e3 * self
                        .get(case.name)
                        .map_or(f64::NAN, |sim| sim.config.rig.delay)
                );
            }
            if let Some(l) = &a.linear_storey_test {
                let _ = write!(
                    out,
                    " Yet the nonlinear virtual test stayed bounded (max |e| = {:.1} mm, peak storey \
                     drift {:.1} mm): the hysteretic storey, cycling beyond its elastic range, \
                     dissipates enough energy per cycle to hold the growing oscillation in a limit \
                     cycle. The same test with the storey linear {}.",
                    1e3 * s.max_abs_error_m,
                    1e3 * s.peak_drift_m.first().copied().unwrap_or(f64::NAN),
                    if l.outcome.is_completed() {
                        format!(
                            "also stayed bounded (max |e| = {:.1} mm)",
                            1e3 * l.max_abs_error_m
                        )
                    } else {
                        format!("stopped at {:.2} s ({})", l.outcome.at_s, l.outcome.reason)
                    }
                );
            }
        }
        out
    }

    fn note(&self, case: &Case, s: &Summary) -> String {
        let e = 1e3 * s.max_abs_error_m;
        let mut out = String::new();
        match (virtual_stable(s), case.paper_stable) {
            (true, true) => {
                let _ = write!(out, "stable, as in the paper; max |e| = {e:.3} mm");
                if let Some(p) = case.paper_max_error_mm {
                    let _ = write!(
                        out,
                        " against the paper's {p} mm{}",
                        if e <= p {
                            " (the virtual rig has no unmodelled dynamics, friction or \
                             specimen nonlinearity, which the real rig has)"
                        } else if s.ground_motion.source.starts_with("built-in") {
                            " (the paper's figure is for the Kobe record ×0.3, this run for the \
                             built-in motion; give `--ground-motion kobe.txt` for a like-for-like \
                             comparison)"
                        } else {
                            ""
                        }
                    );
                }
                out.push('.');
            }
            (false, false) => {
                let _ = write!(
                    out,
                    "unstable, as in the paper: {}.",
                    dss::simulation::verdict_text(s)
                );
            }
            (true, false) => {
                let _ = write!(
                    out,
                    "**differs from the paper**: the virtual test ran to the end within the \
                     divergence limits (max |e| = {e:.3} mm, J2 = {:.1} %). ",
                    s.J2_percent
                );
                out.push_str(
                    "Within a finite test, an oscillation that grows slowly or settles into a limit \
                     cycle need not reach the limits; the linear analysis below (`dss analyze \
                     stability`) tells whether the loop is asymptotically stable.",
                );
            }
            (false, true) => {
                let _ = write!(
                    out,
                    "**differs from the paper**: {}.",
                    dss::simulation::verdict_text(s)
                );
            }
        }
        out
    }
}
