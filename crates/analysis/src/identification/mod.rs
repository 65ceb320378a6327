//! Identification of the transfer system and the specimen from a white-noise test.
//!
//! The paper identifies its rig with band-limited white noise (0.02–100 Hz, 120 s, 1 ms):
//! `a = 75 1/s`, `τ = 6 ms`, `m_p = 114.3 kg`, `c_p = 354.6 N·s/m`, `k_p = 158.4 kN/m`. Here:
//!
//! 1. [`run_test`] drives the virtual rig with that excitation ([`signal`]) and records `u`, `x_p`,
//!    `f_p` ([`record`], CSV with units in the header) — `dss rig identify-test`;
//! 2. [`identify`] estimates the frequency responses by Welch averaging ([`welch`]: H1 of
//!    `u → x_p` with its coherence, the specimen's `x_p → f_p` as the ratio of the cross-spectra
//!    with the command), fits the transfer system (`K`, `a`, `τ`, optionally a servo-valve stage)
//!    and the specimen (`m_p`, `c_p`, `k_p`) ([`fit`]), with jackknife standard errors — `dss
//!    identify`;
//! 3. [`Identification::fragment`] writes the result as a description fragment (`[design]`
//!    `physical` and `transfer`, `rig.delay`) and [`Identification::merge_into`] puts it into a
//!    complete description that `dss design` accepts; Bode plots of data against fit.
//!
//! On the paper's virtual rig with its sensor noise the identification recovers a, τ, m_p and k_p
//! to well within 1 % and c_p within a few per cent (test `identification` in
//! `tests/identification.rs`).
//!
//! # Reference
//! Enokida, R., Stoten, D., Kajiwara, K. (2016), J. Phys.: Conf. Ser. 744, 012039, §2.2 (the
//! identification test); Bendat, J. S., Piersol, A. G. (2010), *Random Data*, 4th ed., Wiley;
//! Pintelon, R., Schoukens, J. (2012), *System Identification: A Frequency Domain Approach*, 2nd ed.

pub mod checks;
pub mod fit;
pub mod fuzzing;
pub mod record;
pub mod signal;
pub mod welch;

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use dss_plot::save_all;
use dss_rig::{Interpolation, Rig, RigSpec, RigStatus, VirtualRig};
use num_complex::Complex64;
use serde::Serialize;

use crate::error::{AnalysisError, Result};
use crate::plant::LinearSpecimen;
use fit::{TransferFitOptions, TransferParams};
use record::IdRecord;
use signal::NoiseOptions;
use welch::Welch;

/// Run the identification test on a virtual rig: the excitation of `opts` as command, the
/// measurements recorded. Errors if the rig reaches its stroke or force limit.
pub fn run_test(spec: &RigSpec, opts: &NoiseOptions) -> Result<IdRecord> {
    let ts = spec.sample_time;
    let u = signal::band_limited_noise(opts, ts)?;
    let mut rig = VirtualRig::new(spec)?;
    let mut m = rig.start()?;
    let n = u.len();
    let (mut x, mut f) = (Vec::with_capacity(n), Vec::with_capacity(n));
    let mut status = RigStatus::OK;
    for (k, &uk) in u.iter().enumerate() {
        x.push(m.x_p);
        f.push(m.f_p);
        status = RigStatus(status.0 | m.status.0);
        if m.status.contains(RigStatus::STROKE_LIMIT) || m.status.contains(RigStatus::FORCE_LIMIT) {
            return Err(AnalysisError::option(
                "rms",
                format!(
                    "the rig reached its {} limit at t = {:.3} s: lower the excitation's RMS ({} m)",
                    if m.status.contains(RigStatus::STROKE_LIMIT) {
                        "stroke"
                    } else {
                        "force"
                    },
                    k as f64 * ts,
                    opts.rms
                ),
            ));
        }
        if k + 1 < n {
            m = rig.step(uk)?;
        }
    }
    rig.stop()?;
    let peak = |v: &[f64]| v.iter().fold(0.0_f64, |a, b| a.max(b.abs()));
    Ok(IdRecord {
        ts,
        description: format!(
            "dss rig identify-test: band-limited white noise {}–{} Hz, {} s, T = {} s, RMS {} m, seed {}\n\
             peaks: |u| = {:.4} m, |x_p| = {:.4} m, |f_p| = {:.1} N; rig flags seen: {}",
            opts.f_lo,
            opts.f_hi,
            opts.duration,
            ts,
            opts.rms,
            opts.seed,
            peak(&u),
            peak(&x),
            peak(&f),
            status
        ),
        u,
        x_p: x,
        f_p: f,
        interpolation: Some(spec.interpolation),
    })
}

/// Options of the identification.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IdentifyOptions {
    /// Welch segment length (samples).
    pub segment: usize,
    /// Band of the transfer-system fit (Hz).
    pub band_transfer: (f64, f64),
    /// Band of the specimen fit (Hz).
    pub band_specimen: (f64, f64),
    /// Fit a servo-valve stage.
    pub servo_valve: bool,
    /// The command interpolation of the rig (default: the record's, else `hold`).
    pub interpolation: Option<Interpolation>,
    /// Jackknife blocks.
    pub blocks: usize,
}

impl Default for IdentifyOptions {
    fn default() -> Self {
        Self {
            segment: 8192,
            band_transfer: (0.5, 20.0),
            band_specimen: (0.5, 20.0),
            servo_valve: false,
            interpolation: None,
            blocks: 10,
        }
    }
}

/// A value with its standard error.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Estimate {
    /// The estimate.
    pub value: f64,
    /// Its standard error (jackknife).
    pub std: f64,
}

/// The identified transfer system.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TransferResult {
    /// Static gain.
    pub gain: Estimate,
    /// `a` (1/s).
    #[serde(rename = "a_per_s")]
    pub a: Estimate,
    /// `τ` after the hold (s).
    pub tau_s: Estimate,
    /// Servo-valve frequency (Hz).
    pub valve_hz: Option<Estimate>,
    /// Servo-valve damping ratio.
    pub valve_zeta: Option<Estimate>,
    /// Band (Hz).
    pub band_hz: (f64, f64),
    /// The model's command interpolation.
    pub interpolation: String,
    /// RMS of `|H1 − H_model| / |H_model|` over the band.
    pub relative_rms_residual: f64,
    /// Median coherence of `u, x_p` over the band (at least [`checks::MIN_COHERENCE`]).
    pub median_coherence: f64,
}

/// The identified specimen.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SpecimenResult {
    /// `m_p` (kg).
    #[serde(rename = "mass_kg")]
    pub mass: Estimate,
    /// `c_p` (N·s/m).
    #[serde(rename = "damping_N_s_m")]
    pub damping: Estimate,
    /// `k_p` (N/m).
    #[serde(rename = "stiffness_N_m")]
    pub stiffness: Estimate,
    /// `ω_p/2π` (Hz).
    pub frequency_hz: f64,
    /// `ζ_p`.
    pub zeta: f64,
    /// Band (Hz).
    pub band_hz: (f64, f64),
    /// Median coherence of `x_p, f_p` over the band (at least [`checks::MIN_COHERENCE`]).
    pub median_coherence: f64,
}

/// The result of an identification.
#[derive(Debug, Clone, Serialize)]
pub struct Identification {
    /// Where the record came from.
    pub source: String,
    /// Sample time (s).
    pub sample_time_s: f64,
    /// Samples.
    pub samples: usize,
    /// Welch segment length and count.
    pub segment: usize,
    /// Segments averaged.
    pub segments: usize,
    /// The transfer system.
    pub transfer: TransferResult,
    /// The specimen.
    pub specimen: SpecimenResult,
    /// Frequencies of the estimates (Hz), for the figures.
    #[serde(skip)]
    pub freq_hz: Vec<f64>,
    /// H1 of `u → x_p`.
    #[serde(skip)]
    pub h_ux: Vec<Complex64>,
    /// Coherence of `u, x_p`.
    #[serde(skip)]
    pub coh_ux: Vec<f64>,
    /// `G_p` estimate.
    #[serde(skip)]
    pub g_p: Vec<Complex64>,
    /// Coherence of `x_p, f_p`.
    #[serde(skip)]
    pub coh_xf: Vec<f64>,
    /// The fitted transfer model at `freq_hz`.
    #[serde(skip)]
    pub h_fit: Vec<Complex64>,
    /// The fitted specimen at `freq_hz`.
    #[serde(skip)]
    pub g_fit: Vec<Complex64>,
}

/// Identify the transfer system and the specimen from a record.
///
/// Refuses bands that reach the record's Nyquist frequency and results that are not physical or
/// not supported by coherent data ([`checks`]).
pub fn identify(rec: &IdRecord, source: &str, opts: &IdentifyOptions) -> Result<Identification> {
    checks::check_band("band-transfer", opts.band_transfer, rec.ts)?;
    checks::check_band("band-specimen", opts.band_specimen, rec.ts)?;
    let welch = Welch::new(&rec.u, &rec.x_p, &rec.f_p, rec.ts, opts.segment)?;
    let interp = opts
        .interpolation
        .or(rec.interpolation)
        .unwrap_or(Interpolation::Hold);
    let topts = TransferFitOptions {
        band: opts.band_transfer,
        servo_valve: opts.servo_valve,
        interpolation: interp,
    };
    let bt = welch.bins(opts.band_transfer.0, opts.band_transfer.1);
    let bs = welch.bins(opts.band_specimen.0, opts.band_specimen.1);
    let ns = welch.count();
    let all = welch.average(|_| true);
    let coh_t: Vec<f64> = bt.iter().map(|&k| all.coh_ux(k)).collect();
    let coh_s: Vec<f64> = bs.iter().map(|&k| all.coh_xf(k)).collect();
    let median_coh_t =
        checks::check_coherence("u, x_p", "--band-transfer", opts.band_transfer, &coh_t)?;
    let median_coh_s =
        checks::check_coherence("x_p, f_p", "--band-specimen", opts.band_specimen, &coh_s)?;
    let (tp, _) = fit::fit_transfer_spectra(&all, &welch.freq_hz, &bt, ns, rec.ts, &topts, None)?;
    let sp = fit::fit_specimen_spectra(&all, &welch.freq_hz, &bs, ns)?;
    checks::check_transfer(&tp, opts.band_transfer)?;
    checks::check_specimen(&sp)?;
    let t_vec = |p: &TransferParams| {
        let mut v = vec![p.gain, p.a, p.tau];
        if let (Some(f), Some(z)) = (p.valve_hz, p.valve_zeta) {
            v.push(f);
            v.push(z);
        }
        v
    };
    let t_std = fit::jackknife(&welch, opts.blocks, &|keep, kept| {
        let s = welch.average(keep);
        let (p, _) =
            fit::fit_transfer_spectra(&s, &welch.freq_hz, &bt, kept, rec.ts, &topts, Some(&tp))?;
        Ok(t_vec(&p))
    })?;
    let s_std = fit::jackknife(&welch, opts.blocks, &|keep, kept| {
        let s = welch.average(keep);
        let p = fit::fit_specimen_spectra(&s, &welch.freq_hz, &bs, kept)?;
        Ok(vec![p.mass, p.damping, p.stiffness])
    })?;
    let freq: Vec<f64> = welch.freq_hz[1..].to_vec();
    let idx: Vec<usize> = (1..welch.freq_hz.len()).collect();
    let h_fit = fit::transfer_frf(&tp, rec.ts, interp, &freq)?;
    let h_band: Vec<Complex64> = bt.iter().map(|&k| all.h_ux(k)).collect();
    let f_band: Vec<f64> = bt.iter().map(|&k| welch.freq_hz[k]).collect();
    let m_band = fit::transfer_frf(&tp, rec.ts, interp, &f_band)?;
    let rel = (h_band
        .iter()
        .zip(&m_band)
        .map(|(h, m)| ((h - m) / m).norm_sqr())
        .sum::<f64>()
        / h_band.len() as f64)
        .sqrt();
    let g_fit: Vec<Complex64> = freq
        .iter()
        .map(|f| {
            let w = 2.0 * std::f64::consts::PI * f;
            Complex64::new(sp.stiffness - sp.mass * w * w, sp.damping * w)
        })
        .collect();
    let est = |v: f64, s: f64| Estimate { value: v, std: s };
    let lin = LinearSpecimen {
        mass: sp.mass,
        damping: sp.damping,
        stiffness: sp.stiffness,
    };
    Ok(Identification {
        source: source.to_string(),
        sample_time_s: rec.ts,
        samples: rec.len(),
        segment: opts.segment,
        segments: ns,
        transfer: TransferResult {
            gain: est(tp.gain, t_std[0]),
            a: est(tp.a, t_std[1]),
            tau_s: est(tp.tau, t_std[2]),
            valve_hz: tp.valve_hz.map(|v| est(v, t_std[3])),
            valve_zeta: tp.valve_zeta.map(|v| est(v, t_std[4])),
            band_hz: opts.band_transfer,
            interpolation: interp.name().to_string(),
            relative_rms_residual: rel,
            median_coherence: median_coh_t,
        },
        specimen: SpecimenResult {
            mass: est(sp.mass, s_std[0]),
            damping: est(sp.damping, s_std[1]),
            stiffness: est(sp.stiffness, s_std[2]),
            frequency_hz: if lin.stiffness > 0.0 && lin.mass > 0.0 {
                lin.omega() / (2.0 * std::f64::consts::PI)
            } else {
                f64::NAN
            },
            zeta: if lin.stiffness > 0.0 && lin.mass > 0.0 {
                lin.zeta()
            } else {
                f64::NAN
            },
            band_hz: opts.band_specimen,
            median_coherence: median_coh_s,
        },
        h_ux: idx.iter().map(|&k| all.h_ux(k)).collect(),
        coh_ux: idx.iter().map(|&k| all.coh_ux(k)).collect(),
        g_p: idx.iter().map(|&k| all.g_p(k)).collect(),
        coh_xf: idx.iter().map(|&k| all.coh_xf(k)).collect(),
        freq_hz: freq,
        h_fit,
        g_fit,
    })
}

/// A TOML number that reads back exactly.
fn num(x: f64) -> String {
    let s = format!("{x:?}");
    if s.contains(['.', 'e', 'E']) {
        s
    } else {
        format!("{s}.0")
    }
}

impl Identification {
    /// The `[design]` transfer model `{ a = … }`: the first-order model the paper's controller
    /// structure inverts (a servo-valve stage would make `K_d̈` improper).
    fn transfer_toml(&self) -> String {
        format!("{{ a = {} }}", num(self.transfer.a.value))
    }

    /// The identified cascade with the servo-valve stage as a transfer function
    /// `{ num = [a ω²], den = [...] }` (descending powers), if one was fitted.
    pub fn cascade_toml(&self) -> Option<String> {
        let t = &self.transfer;
        match (t.valve_hz, t.valve_zeta) {
            (Some(f), Some(z)) => {
                let w = 2.0 * std::f64::consts::PI * f.value;
                let (a, zeta) = (t.a.value, z.value);
                // (s + a)(s² + 2ζω s + ω²)
                let den = [
                    1.0,
                    a + 2.0 * zeta * w,
                    2.0 * zeta * w * a + w * w,
                    a * w * w,
                ];
                Some(format!(
                    "{{ num = [{}], den = [{}] }}",
                    num(a * w * w),
                    den.iter().map(|c| num(*c)).collect::<Vec<_>>().join(", ")
                ))
            }
            _ => None,
        }
    }

    /// The description fragment: `[design]` `physical` and `transfer`, and `[rig]` `delay`.
    pub fn fragment(&self) -> String {
        let t = &self.transfer;
        let s = &self.specimen;
        let mut out = String::new();
        let _ = writeln!(
            out,
            "# Identified by `dss identify` from {} ({} samples at {} s, Welch {} × {} samples, Hann, 50 % overlap).\n\
             # Transfer system over {}–{} Hz (model: sampled a/(s+a)·e^(−sτ), command interpolation \"{}\"):\n\
             #   a = {:.4} ± {:.4} 1/s, τ = {:.4} ± {:.4} ms, static gain {:.5} ± {:.5}\n\
             # Specimen over {}–{} Hz: m_p = {:.3} ± {:.3} kg, c_p = {:.2} ± {:.2} N·s/m, k_p = {:.1} ± {:.1} N/m\n\
             #   (f_p = {:.3} Hz, ζ_p = {:.4}). Uncertainties: jackknife standard errors.\n\
             # Merge into a description (or use --config with dss identify), then `dss design`.",
            self.source,
            self.samples,
            self.sample_time_s,
            self.segments,
            self.segment,
            t.band_hz.0,
            t.band_hz.1,
            t.interpolation,
            t.a.value,
            t.a.std,
            1e3 * t.tau_s.value,
            1e3 * t.tau_s.std,
            t.gain.value,
            t.gain.std,
            s.band_hz.0,
            s.band_hz.1,
            s.mass.value,
            s.mass.std,
            s.damping.value,
            s.damping.std,
            s.stiffness.value,
            s.stiffness.std,
            s.frequency_hz,
            s.zeta,
        );
        if let (Some(f), Some(z), Some(c)) = (t.valve_hz, t.valve_zeta, self.cascade_toml()) {
            let _ = writeln!(
                out,
                "# Servo-valve stage: {:.2} ± {:.2} Hz, ζ_v = {:.3} ± {:.3}. The cascade is\n\
                 #   transfer = {c}\n\
                 # [design] keeps the first-order model the paper's design is written for; with the\n\
                 # cascade (relative degree 3) the design adds properness low-pass stages.",
                f.value, f.std, z.value, z.std
            );
        }
        let _ = writeln!(
            out,
            "\n[design]\nphysical = {{ mass = {}, damping = {}, stiffness = {} }}\ntransfer = {}\n\n[rig]\ndelay = {}",
            num(s.mass.value),
            num(s.damping.value),
            num(s.stiffness.value),
            self.transfer_toml(),
            num(t.tau_s.value)
        );
        out
    }

    /// The `--set` overrides equivalent to the fragment.
    pub fn overrides(&self) -> Vec<String> {
        let s = &self.specimen;
        vec![
            format!(
                "design.physical={{ mass = {}, damping = {}, stiffness = {} }}",
                num(s.mass.value),
                num(s.damping.value),
                num(s.stiffness.value)
            ),
            format!("design.transfer={}", self.transfer_toml()),
            format!("rig.delay={}", num(self.transfer.tau_s.value)),
        ]
    }

    /// A complete description: `base` (TOML text) with the identified values in place, checked
    /// by loading it. A relative ground-motion file is made absolute (against `base_dir`, the base
    /// description's directory), so that the result can be written anywhere.
    pub fn merge_into(&self, base: &str, origin: &str, base_dir: &Path) -> Result<String> {
        let mut table: toml::Table =
            base.parse()
                .map_err(|e: toml::de::Error| AnalysisError::Data {
                    path: origin.to_string(),
                    msg: e.to_string(),
                })?;
        for o in self.overrides() {
            dss::config::apply_override(&mut table, &o)?;
        }
        // A ground-motion file relative to the base description stays found wherever the merged
        // description is written.
        if let Some(toml::Value::Table(gm)) = table.get_mut("ground_motion") {
            if let Some(toml::Value::String(f)) = gm.get_mut("file") {
                let p = Path::new(f.as_str());
                if p.is_relative() {
                    let abs =
                        std::path::absolute(base_dir.join(p)).unwrap_or_else(|_| base_dir.join(p));
                    *f = abs.display().to_string();
                }
            }
        }
        let text = toml::to_string(&table).map_err(|e| AnalysisError::Data {
            path: origin.to_string(),
            msg: e.to_string(),
        })?;
        dss::TestConfig::from_toml(&text, origin, base_dir, &[])?;
        let header: String = self
            .fragment()
            .lines()
            .take_while(|l| l.starts_with('#'))
            .map(|l| format!("{l}\n"))
            .collect();
        Ok(format!("{header}\n{text}"))
    }

    /// The text printed by `dss identify`.
    pub fn text(&self) -> String {
        let t = &self.transfer;
        let s = &self.specimen;
        let mut out = String::new();
        let _ = writeln!(
            out,
            "Identification of {} ({} samples at {} s; Welch: {} segments of {} samples)",
            self.source, self.samples, self.sample_time_s, self.segments, self.segment
        );
        let _ = writeln!(
            out,
            "transfer system ({}–{} Hz, sampled model with \"{}\" interpolation, rel. RMS residual {:.2e}):",
            t.band_hz.0, t.band_hz.1, t.interpolation, t.relative_rms_residual
        );
        let _ = writeln!(out, "  a      = {:>12.4} ± {:.4} 1/s", t.a.value, t.a.std);
        let _ = writeln!(
            out,
            "  τ      = {:>12.4} ± {:.4} ms (after the hold)",
            1e3 * t.tau_s.value,
            1e3 * t.tau_s.std
        );
        let _ = writeln!(out, "  gain   = {:>12.5} ± {:.5}", t.gain.value, t.gain.std);
        if let (Some(f), Some(z)) = (t.valve_hz, t.valve_zeta) {
            let _ = writeln!(out, "  f_v    = {:>12.3} ± {:.3} Hz", f.value, f.std);
            let _ = writeln!(out, "  ζ_v    = {:>12.4} ± {:.4}", z.value, z.std);
        }
        let _ = writeln!(out, "specimen ({}–{} Hz):", s.band_hz.0, s.band_hz.1);
        let _ = writeln!(
            out,
            "  m_p    = {:>12.3} ± {:.3} kg",
            s.mass.value, s.mass.std
        );
        let _ = writeln!(
            out,
            "  c_p    = {:>12.2} ± {:.2} N·s/m",
            s.damping.value, s.damping.std
        );
        let _ = writeln!(
            out,
            "  k_p    = {:>12.1} ± {:.1} N/m",
            s.stiffness.value, s.stiffness.std
        );
        let _ = writeln!(
            out,
            "  f_p    = {:>12.4} Hz, ζ_p = {:.4}",
            s.frequency_hz, s.zeta
        );
        out
    }

    /// The Bode plots, `(file stem, figure)`: the transfer system u → x_p (dimensionless, in
    /// dB) and the specimen's dynamic stiffness x_p → f_p (in N/m on a log axis), each with the
    /// data, the fit and the coherence over 0.1–100 Hz.
    pub fn figures(&self) -> Vec<(&'static str, dss_plot::Figure)> {
        let keep: Vec<usize> = (0..self.freq_hz.len())
            .filter(|&i| self.freq_hz[i] >= 0.1 && self.freq_hz[i] <= 100.0)
            .collect();
        let pick = |v: &[Complex64]| keep.iter().map(|&i| v[i]).collect::<Vec<_>>();
        let pickf = |v: &[f64]| keep.iter().map(|&i| v[i]).collect::<Vec<_>>();
        let f = pickf(&self.freq_hz);
        let mut transfer = dss_plot::bode(
            &f,
            &[
                ("H1 u → x_p (data)", pick(&self.h_ux)),
                ("fit", pick(&self.h_fit)),
            ],
            Some(&[("coherence u, x_p", pickf(&self.coh_ux))]),
        );
        transfer.title = format!(
            "Transfer system: a = {:.3} 1/s, τ = {:.3} ms (fit {}–{} Hz)",
            self.transfer.a.value,
            1e3 * self.transfer.tau_s.value,
            self.transfer.band_hz.0,
            self.transfer.band_hz.1
        );
        let mut specimen = dss_plot::bode_absolute(
            &f,
            &[
                ("G_p x_p → f_p (data)", pick(&self.g_p)),
                ("fit", pick(&self.g_fit)),
            ],
            Some(&[("coherence x_p, f_p", pickf(&self.coh_xf))]),
            "N/m",
        );
        specimen.title = format!(
            "Specimen: m_p = {:.2} kg, c_p = {:.1} N·s/m, k_p = {:.0} N/m (fit {}–{} Hz)",
            self.specimen.mass.value,
            self.specimen.damping.value,
            self.specimen.stiffness.value,
            self.specimen.band_hz.0,
            self.specimen.band_hz.1
        );
        vec![("bode-transfer", transfer), ("bode-specimen", specimen)]
    }

    /// Write `identified.toml` (fragment), `identification.json` and the Bode plots
    /// `bode-transfer.png/svg`, `bode-specimen.png/svg` into `dir`.
    pub fn write(&self, dir: &Path, figures: bool) -> Result<Vec<PathBuf>> {
        std::fs::create_dir_all(dir).map_err(|e| AnalysisError::io(dir, e))?;
        let mut files = Vec::new();
        let p = dir.join("identified.toml");
        std::fs::write(&p, self.fragment()).map_err(|e| AnalysisError::io(&p, e))?;
        files.push(p);
        let p = dir.join("identification.json");
        let text = serde_json::to_string_pretty(self)
            .map_err(|e| AnalysisError::Numerical(e.to_string()))?;
        std::fs::write(&p, text + "\n").map_err(|e| AnalysisError::io(&p, e))?;
        files.push(p);
        if figures {
            for (stem, fig) in self.figures() {
                files.extend(save_all(&fig, dir.join(stem))?);
            }
        }
        Ok(files)
    }
}
