//! Seeded random streams, one per purpose, so that a change in how often one sensor draws does not
//! shift the numbers any other part sees.

/// What a stream is used for; its index is mixed into the stream's seed.
#[derive(Clone, Copy, Debug)]
pub(crate) enum Purpose {
    Placement = 1,
    Wheels = 2,
    Proximity = 3,
    Light = 4,
    Ground = 5,
    RangeAndBearing = 6,
}

/// SplitMix64's increment.
const GAMMA: u64 = 0x9E37_79B9_7F4A_7C15;

/// SplitMix64's finaliser of `z + γ`: spreads a user seed over all 64 bits, and is the generator's
/// output for state `z`.
pub fn mix(mut z: u64) -> u64 {
    z = z.wrapping_add(GAMMA);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// The SplitMix64 generator: the world's streams and the buses' fault streams.
#[derive(Clone, Debug)]
pub(crate) struct SplitMix64(pub(crate) u64);

impl SplitMix64 {
    #[inline]
    pub(crate) fn next_u64(&mut self) -> u64 {
        let out = mix(self.0);
        self.0 = self.0.wrapping_add(GAMMA);
        out
    }
}

/// A SplitMix64 stream with the few distributions the simulator needs.
///
/// Each 64-bit output gives two 24-bit uniforms (bits 40..64, then 16..40), so the noise of a
/// sensor array costs one generator step per two readings.
#[derive(Clone, Debug)]
pub(crate) struct Stream {
    generator: SplitMix64,
    /// The second uniform of the last output, if not used yet.
    spare: Option<u32>,
}

impl Stream {
    pub(crate) fn new(seed: u64, purpose: Purpose) -> Self {
        Self {
            generator: SplitMix64(mix(seed ^ mix(purpose as u64))),
            spare: None,
        }
    }

    #[inline]
    fn next_u64(&mut self) -> u64 {
        self.generator.next_u64()
    }

    #[inline]
    fn bits24(&mut self) -> u32 {
        match self.spare.take() {
            Some(b) => b,
            None => {
                let x = self.next_u64();
                self.spare = Some(((x >> 16) & 0xFF_FFFF) as u32);
                (x >> 40) as u32
            }
        }
    }

    /// Uniform in [0, 1) with 24 bits.
    #[inline]
    pub(crate) fn unit(&mut self) -> f32 {
        self.bits24() as f32 * (1.0 / (1u32 << 24) as f32)
    }

    /// Uniform in [−half, half).
    #[inline]
    pub(crate) fn symmetric(&mut self, half: f32) -> f32 {
        symmetric_from(self.bits24(), half)
    }

    /// N draws of U(−half, half), two per generator step (the same numbers as calling
    /// [`Stream::symmetric`] N times), returned by value so that the caller adds them to its
    /// readings in registers.
    #[inline]
    pub(crate) fn symmetric_array<const N: usize>(&mut self, half: f32) -> [f32; N] {
        // The 24-bit integers first (one generator step per two), then all converted in one
        // loop that vectorises.
        let mut bits = [0u32; N];
        let mut start = 0;
        if let (Some(b), Some(first)) = (self.spare, bits.first_mut()) {
            *first = b;
            self.spare = None;
            start = 1;
        }
        let mut pairs = bits[start..].chunks_exact_mut(2);
        for pair in &mut pairs {
            let x = self.next_u64();
            pair[0] = (x >> 40) as u32;
            pair[1] = ((x >> 16) & 0xFF_FFFF) as u32;
        }
        if let [last] = pairs.into_remainder() {
            *last = self.bits24();
        }
        bits.map(|b| symmetric_from(b, half))
    }

    /// Uniform in (0, 1] with 53 bits.
    #[inline]
    fn open_unit(&mut self) -> f64 {
        ((self.next_u64() >> 11) + 1) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    /// Standard normal, by Marsaglia and Tsang's ziggurat: one generator step and a table
    /// lookup for 98.8 % of the draws, exact in the tail.
    ///
    /// The rectangle test is inlined into the caller; the rest of the draw is out of line.
    #[inline]
    pub(crate) fn normal(&mut self) -> f32 {
        let z = ziggurat();
        let bits = self.next_u64();
        let layer = (bits & (LAYERS as u64 - 1)) as usize;
        // Uniform in [−1, 1) from the 53 bits the layer index does not use.
        let u = (bits >> 11) as f64 * (2.0 / (1u64 << 53) as f64) - 1.0;
        let x = u * z.x[layer];
        if x.abs() < z.x[layer + 1] {
            return x as f32;
        }
        self.normal_outside(z, layer, u, x)
    }

    /// The rest of [`Stream::normal`] for a draw `x = u · x[layer]` outside its layer's
    /// rectangle: the tail or the wedge, then new draws until one is accepted.
    #[cold]
    #[inline(never)]
    fn normal_outside(&mut self, z: &Ziggurat, mut layer: usize, mut u: f64, mut x: f64) -> f32 {
        loop {
            if layer == 0 {
                // The tail beyond R, by Marsaglia's exponential method.
                loop {
                    let a = -self.open_unit().ln() / ZIGGURAT_R;
                    let b = -self.open_unit().ln();
                    if 2.0 * b > a * a {
                        return (ZIGGURAT_R + a).copysign(u) as f32;
                    }
                }
            }
            // The wedge between the layer's rectangle and the curve.
            let y = z.f[layer] + self.open_unit() * (z.f[layer + 1] - z.f[layer]);
            if y < (-0.5 * x * x).exp() {
                return x as f32;
            }
            let bits = self.next_u64();
            layer = (bits & (LAYERS as u64 - 1)) as usize;
            u = (bits >> 11) as f64 * (2.0 / (1u64 << 53) as f64) - 1.0;
            x = u * z.x[layer];
            if x.abs() < z.x[layer + 1] {
                return x as f32;
            }
        }
    }
}

/// `half · (2u − 1)` for the uniform `u = bits / 2²⁴` (24 bits), computed as
/// `half · ((bits − 2²³) · 2⁻²³)`: the bracket is exact either way (an integer below 2²⁴ scaled by a
/// power of two), so both give the one rounding of the same product — the same numbers in fewer
/// operations, with a signed conversion that vectorises.
#[inline]
fn symmetric_from(bits: u32, half: f32) -> f32 {
    const HALF_UNIT: f32 = 1.0 / (1u32 << 23) as f32;
    half * ((bits as i32 - (1 << 23)) as f32 * HALF_UNIT)
}

/// Layers of the normal ziggurat.
const LAYERS: usize = 128;
/// Right edge of the base layer of the 128-layer normal ziggurat (Marsaglia & Tsang 2000).
const ZIGGURAT_R: f64 = 3.442619855899;
/// Area of each layer (and of the base layer with its tail).
const ZIGGURAT_AREA: f64 = 9.912_563_035_262_17e-3;

/// The ziggurat's layer edges `x[i]` (x[0] the base layer's pseudo-width, x[1] = R, x[LAYERS]
/// = 0) and the curve there, `f[i] = exp(−x[i]²/2)`.
struct Ziggurat {
    x: [f64; LAYERS + 1],
    f: [f64; LAYERS + 1],
}

fn ziggurat() -> &'static Ziggurat {
    static TABLES: std::sync::OnceLock<Ziggurat> = std::sync::OnceLock::new();
    TABLES.get_or_init(|| {
        let curve = |x: f64| (-0.5 * x * x).exp();
        let mut x = [0.0; LAYERS + 1];
        x[0] = ZIGGURAT_AREA / curve(ZIGGURAT_R);
        x[1] = ZIGGURAT_R;
        for i in 1..LAYERS - 1 {
            x[i + 1] = (-2.0 * (ZIGGURAT_AREA / x[i] + curve(x[i])).ln()).sqrt();
        }
        x[LAYERS] = 0.0;
        let mut f = x.map(curve);
        // The base layer's rectangle reaches the curve's value at R.
        f[0] = curve(ZIGGURAT_R);
        Ziggurat { x, f }
    })
}

/// Independent losses, each with chance `p`, drawn as the lengths of the runs of losses
/// between two survivals (geometric): one draw per survivor instead of one per trial — most
/// range-and-bearing messages are lost. The same distribution as a Bernoulli draw per trial.
#[derive(Clone, Debug)]
pub(crate) struct Losses {
    stream: Stream,
    p: f32,
    /// `ln p`, for the run lengths.
    ln_p: f32,
    /// Losses before the next survival.
    left: u64,
}

impl Losses {
    pub(crate) fn new(stream: Stream, p: f32) -> Self {
        let mut losses = Losses {
            stream,
            p,
            ln_p: p.ln(),
            left: 0,
        };
        losses.left = losses.run();
        losses
    }

    /// Length of the next run of losses: P(k) = p^k (1 − p).
    fn run(&mut self) -> u64 {
        if self.p <= 0.0 {
            0
        } else if self.p >= 1.0 {
            u64::MAX
        } else {
            // ⌊ln U / ln p⌋ for U uniform in (0, 1] on a 2⁻³² grid, in f32 (the C library's
            // fastest logarithm): runs longer than ln 2⁻³² / ln p (136 at p = 0.85) are cut there,
            // a chance of p¹³⁷ ≈ 2·10⁻¹⁰ per run.
            let u = ((self.stream.next_u64() >> 32) + 1) as f32 * (1.0 / 4_294_967_296.0);
            (u.ln() / self.ln_p) as u64
        }
    }

    /// Whether the next trial is a loss.
    #[inline]
    pub(crate) fn lost(&mut self) -> bool {
        if self.left > 0 {
            self.left -= 1;
            true
        } else {
            self.left = self.run();
            false
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn streams_are_reproducible_and_distinct() {
        let mut a = Stream::new(7, Purpose::Wheels);
        let mut b = Stream::new(7, Purpose::Wheels);
        let mut c = Stream::new(7, Purpose::Light);
        let xa: Vec<f32> = (0..8).map(|_| a.unit()).collect();
        let xb: Vec<f32> = (0..8).map(|_| b.unit()).collect();
        let xc: Vec<f32> = (0..8).map(|_| c.unit()).collect();
        assert_eq!(xa, xb);
        assert_ne!(xa, xc);
    }

    #[test]
    fn batched_noise_equals_one_at_a_time() {
        fn check<const N: usize>(offset: usize) {
            let mut a = Stream::new(3, Purpose::Light);
            let mut b = a.clone();
            for _ in 0..offset {
                a.unit();
                b.unit();
            }
            let one_by_one: Vec<f32> = (0..N).map(|_| b.symmetric(0.05)).collect();
            assert_eq!(
                a.symmetric_array::<N>(0.05).to_vec(),
                one_by_one,
                "{offset}, {N}"
            );
            assert_eq!(a.unit(), b.unit());
        }
        for offset in [0, 1] {
            check::<0>(offset);
            check::<1>(offset);
            check::<3>(offset);
            check::<8>(offset);
            check::<19>(offset);
        }
    }

    #[test]
    fn normal_follows_the_standard_normal_cdf() {
        let mut s = Stream::new(2, Purpose::Wheels);
        let n = 1_000_000;
        let draws: Vec<f64> = (0..n).map(|_| s.normal() as f64).collect();
        // Φ at a few points (the tail beyond R = 3.44 included).
        for (x, phi) in [
            (-3.5, 2.326_290_790_355_25e-4),
            (-2.0, 0.022_750_131_948_179),
            (-1.0, 0.158_655_253_931_457),
            (-0.3, 0.382_088_577_811_047),
            (0.0, 0.5),
            (0.7, 0.758_036_347_776_927),
            (1.5, 0.933_192_798_731_142),
            (3.0, 0.998_650_101_968_37),
            (3.6, 0.999_840_891_409_842),
        ] {
            let below = draws.iter().filter(|&&z| z < x).count() as f64 / n as f64;
            let se = (phi * (1.0 - phi) / n as f64).sqrt();
            assert!(
                (below - phi).abs() < 4.0 * se + 1e-9,
                "P(z < {x}) = {below}, Φ = {phi}"
            );
        }
    }

    #[test]
    fn losses_are_independent_with_the_given_chance() {
        for p in [0.0f32, 0.3, 0.85, 1.0] {
            let mut losses = Losses::new(Stream::new(4, Purpose::RangeAndBearing), p);
            let n = 400_000;
            let seq: Vec<bool> = (0..n).map(|_| losses.lost()).collect();
            let rate = seq.iter().filter(|&&l| l).count() as f64 / n as f64;
            let p = p as f64;
            let se = (p * (1.0 - p) / n as f64).sqrt();
            assert!((rate - p).abs() <= 4.0 * se, "p {p}: rate {rate}");
            // A loss after a loss is as likely as after a survival.
            let after_loss = seq.windows(2).filter(|w| w[0]);
            let (pairs, both) = after_loss.fold((0, 0), |(n, k), w| (n + 1, k + w[1] as usize));
            if pairs > 0 && p < 1.0 {
                let cond = both as f64 / pairs as f64;
                let se = (p * (1.0 - p) / pairs as f64).sqrt();
                assert!((cond - p).abs() <= 4.0 * se, "p {p}: after a loss {cond}");
            }
        }
    }

    #[test]
    fn symmetric_draws_are_half_of_two_u_minus_one_bit_for_bit() {
        for half in [0.05f32, 1.0, 0.3, 1e-30, 7.5e3] {
            for bits in (0..1u32 << 24)
                .step_by(4099)
                .chain([0, (1 << 23) - 1, (1 << 24) - 1])
            {
                let u = bits as f32 * (1.0 / (1u32 << 24) as f32);
                let expected = half * (2.0 * u - 1.0);
                assert_eq!(symmetric_from(bits, half).to_bits(), expected.to_bits());
            }
        }
    }

    #[test]
    fn normal_has_unit_variance() {
        let mut s = Stream::new(1, Purpose::Wheels);
        let n = 200_000;
        let (mut sum, mut sq) = (0.0f64, 0.0f64);
        for _ in 0..n {
            let z = s.normal() as f64;
            sum += z;
            sq += z * z;
        }
        let mean = sum / n as f64;
        let var = sq / n as f64 - mean * mean;
        assert!(mean.abs() < 0.01, "{mean}");
        assert!((var - 1.0).abs() < 0.02, "{var}");
    }
}
