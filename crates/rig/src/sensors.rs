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
                let code = round(quotient(v, d, self.inv_step)).clamp(self.code_min, self.code_max);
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

/// `v / d` where rounding it can tell, else `v · (1/d)`: the product differs from the correctly
/// rounded quotient by at most a few ulps, which moves `round` only when the quotient is within
/// them of a half-integer; there (a window of 1e-9, far wider than the ulps) the division is
/// done. So the codes are those of `round(v / d)`, bit for bit, without a division per reading
/// (a division's latency was a sixth of a reading). `v` is clipped to the range, so |v/d| is at
/// most 2^{bits−1} and the products' error below 1e-10.
#[inline]
fn quotient(v: f64, d: f64, inv_d: f64) -> f64 {
    let q = v * inv_d;
    // |q| ≤ 2^{bits−1} + 1 after the clip, so `as i64` truncates it exactly.
    let frac = (q - q as i64 as f64).abs();
    if (frac - 0.5).abs() < 1e-9 { v / d } else { q }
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
mod quotient_tests {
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
                let got = super::round(super::quotient(v, d, inv));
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
