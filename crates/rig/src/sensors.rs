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
//! # Reference
//! B. Widrow, I. Kollár (2008), *Quantization Noise*, Cambridge University Press, ch. 4
//! (the uniform mid-tread quantiser); G. Marsaglia, W. W. Tsang (2000), "The ziggurat method for
//! generating random variables", J. Stat. Softw. 5(8) (the Gaussian draws, as implemented by
//! `rand_distr::StandardNormal`).

use crate::SensorSpec;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;

/// One sensor and its noise stream.
#[derive(Clone, Debug)]
pub(crate) struct Sensor {
    spec: SensorSpec,
    step: Option<f64>,
    code_min: f64,
    code_max: f64,
    rng: ChaCha8Rng,
    seed: u64,
    stream: u64,
}

impl Sensor {
    /// A sensor reading from stream `stream` of `seed`.
    pub fn new(spec: SensorSpec, seed: u64, stream: u64) -> Self {
        let step = spec.step();
        let half = spec.bits.saturating_sub(1);
        let codes = 2f64.powi(half as i32);
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        rng.set_stream(stream);
        Sensor {
            spec,
            step,
            code_min: -codes,
            code_max: codes - 1.0,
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
        let r = self.spec.range;
        let fault = v.abs() > r;
        let v = v.clamp(-r, r);
        match self.step {
            None => (v, fault),
            Some(d) => {
                let code = round(v / d).clamp(self.code_min, self.code_max);
                (code * d, fault)
            }
        }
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
    if frac >= 0.5 {
        t + 1.0
    } else if frac <= -0.5 {
        t - 1.0
    } else if t == 0.0 {
        // −0.3 rounds to −0, as f64::round.
        0.0_f64.copysign(x)
    } else {
        t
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
