//! Sensors: LVDT and load cell with offset, Gaussian noise, clipping and quantisation.
//!
//! A reading of the true value y is
//!
//! ```text
//! r = q(clip(y + offset + σ·n)),   n ~ N(0, 1) white, one draw per sample,
//! clip to ±range,                  beyond it the reading is clipped and SENSOR_FAULT raised,
//! q(v) = Δ·round(v/Δ),  Δ = 2·range/2^bits, codes −2^{bits−1} … 2^{bits−1} − 1
//! ```
//!
//! (a bipolar converter with two's-complement codes, mid-tread quantiser; no quantisation when
//! bits = 0). Each sensor draws from its own ChaCha8 stream of the rig's seed, so switching the
//! noise of one sensor on or off leaves the other's sequence unchanged, and restarting the rig
//! restarts both sequences.
//!
//! The converter itself ([`Converter`]: clip, then quantise) is also the D/A converter of the
//! command (`[rig.command_converter]`), without offset and noise: u_applied = q(clip(u)), a
//! saturated command raising `COMMAND_SATURATION` (reported, not a stop).
//!
//! # Reference
//! B. Widrow, I. Kollár (2008), *Quantization Noise*, Cambridge University Press, ch. 4
//! (the uniform mid-tread quantiser); G. Marsaglia, W. W. Tsang (2000), "The ziggurat method for
//! generating random variables", J. Stat. Softw. 5(8) (the Gaussian draws, as implemented by
//! `rand_distr::StandardNormal`).

use crate::SensorSpec;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;

/// A bipolar converter of range ±`range` and `bits` bits (0: no quantisation): clip to the
/// range, then the mid-tread quantiser `q(v) = Δ·round(v/Δ)`, Δ = 2·range/2^bits, codes
/// −2^{bits−1} … 2^{bits−1} − 1. The one converter model of the rig: the sensors' A/D
/// converters and the command's D/A converter (`[rig.command_converter]`) are both one.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Converter {
    range: f64,
    step: Option<f64>,
    /// 1/Δ (0 without quantisation).
    inv_step: f64,
    code_min: f64,
    code_max: f64,
}

impl Converter {
    /// A converter of range ±`range` with `bits` bits (0: no quantisation).
    pub fn new(range: f64, bits: u32) -> Self {
        let step = (bits > 0).then(|| 2.0 * range / 2f64.powi(bits as i32));
        let codes = 2f64.powi(bits.saturating_sub(1) as i32);
        Converter {
            range,
            step,
            inv_step: step.map_or(0.0, |d| 1.0 / d),
            code_min: -codes,
            code_max: codes - 1.0,
        }
    }

    /// Converts `v`: the value clipped to ±range and quantised, and whether it was clipped
    /// (|v| > range).
    #[inline]
    pub fn convert(&self, v: f64) -> (f64, bool) {
        let r = self.range;
        let clipped = v.abs() > r;
        let v = v.clamp(-r, r);
        match self.step {
            None => (v, clipped),
            Some(d) => {
                let code = code(v, d, self.inv_step).clamp(self.code_min, self.code_max);
                (code * d, clipped)
            }
        }
    }
}

/// One sensor and its noise stream.
#[derive(Clone, Debug)]
pub(crate) struct Sensor {
    spec: SensorSpec,
    converter: Converter,
    rng: ChaCha8Rng,
    seed: u64,
    stream: u64,
}

impl Sensor {
    /// A sensor reading from stream `stream` of `seed`.
    pub fn new(spec: SensorSpec, seed: u64, stream: u64) -> Self {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        rng.set_stream(stream);
        Sensor {
            spec,
            converter: Converter::new(spec.range, spec.bits),
            rng,
            seed,
            stream,
        }
    }

    /// Restarts the noise sequence.
    pub fn reset(&mut self) {
        let mut rng = ChaCha8Rng::seed_from_u64(self.seed);
        rng.set_stream(self.stream);
        self.rng = rng;
    }

    /// Reads the true value `y`; returns the reading and whether it was clipped.
    #[inline]
    pub fn read(&mut self, y: f64) -> (f64, bool) {
        let mut v = y + self.spec.offset;
        if self.spec.noise_std > 0.0 {
            let n: f64 = self.rng.sample(StandardNormal);
            v += self.spec.noise_std * n;
        }
        self.converter.convert(v)
    }
}

/// 2^52: adding and subtracting it rounds a value of [0, 2^51) to the nearest integer.
const SHIFT: f64 = 4_503_599_627_370_496.0;

/// The code `round(v / d)` (half away from zero), bit for bit, without a division and without
/// integer conversions: q = v · (1/d) differs from the rounded quotient v/d by at most a few ulps
/// (a relative 2^-51), which moves the rounding only when q is within them of a half-integer. q
/// is rounded to the nearest integer by the 2^52 shift (ties to even, exact below 2^51) and the
/// sign put back; where |q| is within `1e-9 + |q|·2^-40` of a half-integer (a window far wider
/// than the ulps; it covers every |q| ≥ 2^39, where the shift would not be exact, and NaN) the
/// division and [`round`] are done. `v` is clipped to the range, so |q| is at most 2^31 + 1 (32
/// bits) and the window is rarely entered.
#[inline]
fn code(v: f64, d: f64, inv_d: f64) -> f64 {
    let q = v * inv_d;
    let a = q.abs();
    let r = (a + SHIFT) - SHIFT;
    // How far a's fraction is from one half (a − r is exact: r is within a factor 2 of a, or 0).
    let off_half = 0.5 - (a - r).abs();
    let window = 1e-9 + a * (1.0 / 1_099_511_627_776.0); // 2^-40
    if off_half >= window {
        // r ≥ 0 has the magnitude of the rounded q; its sign is q's (−0 for −0.3, as f64::round).
        r.copysign(q)
    } else {
        // Near a half-integer, or NaN (every comparison with NaN is false).
        round(v / d)
    }
}

/// `x.round()` (half away from zero) without the call into libm that `f64::round` is on a
/// baseline x86-64 target (`roundsd` needs SSE4.1): the quantiser runs twice per sample. For
/// `|x| < 2^52` the truncation `x as i64` and the fraction `x − trunc(x)` are exact; larger
/// values, infinities and NaN are returned as they are (they are integers or not numbers).
#[inline]
fn round(x: f64) -> f64 {
    const INTEGERS_FROM: f64 = 4_503_599_627_370_496.0; // 2^52
    if x.is_nan() || x.abs() >= INTEGERS_FROM {
        return x;
    }
    let t = x as i64 as f64;
    let frac = x - t;
    // Without branches on the fraction: with noise on the reading it is random, and a branch
    // on it is mispredicted every other time.
    let r = t + f64::from(i32::from(frac >= 0.5) - i32::from(frac <= -0.5));
    // −0.3 rounds to −0, as f64::round (r is 0 only when t is).
    if r == 0.0 { 0.0_f64.copysign(x) } else { r }
}

#[cfg(test)]
mod code_tests {
    /// The codes through the reciprocal are those of the division, near half-integers too.
    #[test]
    fn codes_are_those_of_the_division() {
        let mut u = 0x9E37_79B9_7F4A_7C15_u64;
        for d in [0.038 * 2.0 / 262_144.0, 2e4 / 262_144.0, 1e-7, 0.3, 3.0] {
            let inv = 1.0 / d;
            for i in 0..100_000 {
                u ^= u << 13;
                u ^= u >> 7;
                u ^= u << 17;
                let m = (u >> 11) as f64 / (1u64 << 53) as f64 - 0.5;
                // Spread over ±2^17 codes, and exact half-codes (and their neighbours).
                let v = if i % 2 == 0 {
                    m * 2.0 * 131_072.0 * d
                } else {
                    let h = ((m * 262_144.0) as i64 as f64 + 0.5) * d;
                    [h, h * (1.0 + f64::EPSILON), h * (1.0 - f64::EPSILON)][i % 3]
                };
                let want = super::round(v / d);
                let got = super::code(v, d, inv);
                assert_eq!(got.to_bits(), want.to_bits(), "v = {v:e}, d = {d:e}");
            }
        }
    }
}

#[cfg(test)]
mod round_tests {
    #[test]
    fn round_is_f64_round_bit_for_bit() {
        let mut xs = vec![
            0.0,
            -0.0,
            0.5,
            -0.5,
            1.5,
            -1.5,
            2.5,
            -2.5,
            0.49999999999999994,
            -0.49999999999999994,
            4_503_599_627_370_495.5,
            -4_503_599_627_370_495.5,
            4_503_599_627_370_496.0,
            9.0e18,
            1e300,
            f64::MAX,
            f64::MIN_POSITIVE,
            f64::INFINITY,
            f64::NEG_INFINITY,
        ];
        // A deterministic spread of magnitudes and fractions.
        let mut u = 0x9E37_79B9_7F4A_7C15_u64;
        for _ in 0..200_000 {
            u ^= u << 13;
            u ^= u >> 7;
            u ^= u << 17;
            let m = (u >> 11) as f64 / (1u64 << 53) as f64;
            let e = ((u & 0x3f) as i32) - 8;
            let x = (m - 0.5) * 2f64.powi(e);
            xs.push(x);
            xs.push(x.trunc() + 0.5);
        }
        for x in xs {
            assert_eq!(super::round(x).to_bits(), x.round().to_bits(), "{x:e}");
        }
        assert!(super::round(f64::NAN).is_nan());
    }
}

#[cfg(test)]
mod converter_tests {
    use super::Converter;

    /// Saturation at ±range and the mid-tread codes, on known values.
    #[test]
    fn clips_then_quantises_exactly() {
        // 3 bits over ±1: Δ = 0.25, codes −4 … 3, i.e. −1.0 … 0.75.
        let c = Converter::new(1.0, 3);
        for (v, want, clipped) in [
            (0.0, 0.0, false),
            (0.1, 0.0, false),
            (0.13, 0.25, false),
            (-0.13, -0.25, false),
            (0.375, 0.5, false), // half a step rounds away from zero
            (-0.375, -0.5, false),
            (0.9, 0.75, false), // the top code is 2^{bits−1} − 1
            (1.0, 0.75, false),
            (1.5, 0.75, true),
            (-1.0, -1.0, false),
            (-7.0, -1.0, true),
        ] {
            let (got, c_out) = c.convert(v);
            assert_eq!((got, c_out), (want, clipped), "{v}");
        }
        // Without quantisation: the clip alone, the value unchanged inside the range.
        let c = Converter::new(0.038, 0);
        assert_eq!(c.convert(0.012_345_678_9), (0.012_345_678_9, false));
        assert_eq!(c.convert(29.7), (0.038, true));
        assert_eq!(c.convert(-29.7), (-0.038, true));
        // 18 bits over ±38 mm: Δ = 0.076/2^18 m, codes exactly.
        let c = Converter::new(0.038, 18);
        let d = 0.076 / 262_144.0;
        assert_eq!(c.convert(1000.4 * d), (1000.0 * d, false));
        assert_eq!(c.convert(-1000.6 * d), (-1001.0 * d, false));
        assert_eq!(c.convert(0.05), (131_071.0 * d, true));
    }
}

#[cfg(test)]
mod exact_codes_tests {
    use super::Converter;

    /// The converter's reading against its definition, `Δ·clamp(round(clip(v)/Δ))` with the
    /// division and `f64::round`, bit for bit: every resolution from 2 to 32 bits, values spread
    /// over the range, exact half-codes and their neighbours a few ulps away, beyond the range,
    /// ±0 and NaN.
    #[test]
    fn readings_are_the_definition_bit_for_bit() {
        let mut u = 0x2545_F491_4F6C_DD1D_u64;
        let mut next = move || {
            u ^= u << 13;
            u ^= u >> 7;
            u ^= u << 17;
            (u >> 11) as f64 / (1u64 << 53) as f64
        };
        for bits in [2, 3, 8, 12, 16, 18, 20, 24, 28, 31, 32] {
            for range in [0.038, 0.12, 25e3, 1.0, 3.3e-7] {
                let c = Converter::new(range, bits);
                let d = 2.0 * range / 2f64.powi(bits as i32);
                let top = 2f64.powi(bits as i32 - 1);
                let want = |v: f64| -> (f64, bool) {
                    let w = v.clamp(-range, range);
                    ((w / d).round().clamp(-top, top - 1.0) * d, v.abs() > range)
                };
                let check = |v: f64| {
                    let (got, clipped) = c.convert(v);
                    let (w, wc) = want(v);
                    assert_eq!(
                        (got.to_bits(), clipped),
                        (w.to_bits(), wc),
                        "{bits} bits, range {range:e}, v = {v:e}"
                    );
                };
                for v in [
                    0.0,
                    -0.0,
                    range,
                    -range,
                    2.0 * range,
                    -2.0 * range,
                    0.3 * d,
                    -0.3 * d,
                ] {
                    check(v);
                }
                for _ in 0..20_000 {
                    let m = 2.0 * next() - 1.0;
                    check(1.1 * m * range);
                    // A half-code and its neighbours: exact ties, and products a few ulps off.
                    let h = ((m * top).trunc() + 0.5f64.copysign(m)) * d;
                    let mut x = h;
                    for _ in 0..4 {
                        check(x);
                        check(-x);
                        x = f64::from_bits(x.to_bits() + 1);
                    }
                    let mut x = h;
                    for _ in 0..4 {
                        x = f64::from_bits(x.to_bits() - 1);
                        check(x);
                    }
                }
                let (n, clipped) = c.convert(f64::NAN);
                assert!(n.is_nan() && !clipped);
            }
        }
    }
}
