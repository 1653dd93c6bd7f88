//! The one pass over the rules that a controller sample makes ([`super::RuleBase::evaluate`]),
//! and the paths it is compiled for: four f64 lanes as two SSE2 registers (baseline x86-64) or
//! one AVX register (AVX2 hosts, chosen at run time). Each path makes the same IEEE
//! multiplications and additions in the same order, lane by lane (no FMA, no reassociation),
//! so every path gives the same bits.

use super::{Block, SETS};

/// How a rule base is evaluated: the pass compiled for the baseline x86-64 target (SSE2, two
/// lanes a register), or for AVX2 (four), chosen at run time.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Path {
    Baseline,
    Avx2,
}

impl Path {
    /// AVX2 where the host has it, unless the environment variable `WMR_SIMD=baseline` asks for
    /// the baseline path (read once per process).
    pub fn detected() -> Path {
        use std::sync::atomic::{AtomicU8, Ordering};
        // 0: not yet decided, 1: baseline, 2: AVX2. A plain atomic: nothing for the FMU's
        // library to free when it is unloaded.
        static CHOSEN: AtomicU8 = AtomicU8::new(0);
        match CHOSEN.load(Ordering::Relaxed) {
            1 => Path::Baseline,
            2 => Path::Avx2,
            _ => {
                let forced = std::env::var_os("WMR_SIMD").is_some_and(|v| v == "baseline");
                let path = if !forced && Path::Avx2.available() {
                    Path::Avx2
                } else {
                    Path::Baseline
                };
                CHOSEN.store(if path == Path::Avx2 { 2 } else { 1 }, Ordering::Relaxed);
                path
            }
        }
    }

    /// Whether this host can run the path.
    pub fn available(self) -> bool {
        match self {
            Path::Baseline => true,
            #[cfg(target_arch = "x86_64")]
            Path::Avx2 => std::arch::is_x86_feature_detected!("avx2"),
            #[cfg(not(target_arch = "x86_64"))]
            Path::Avx2 => false,
        }
    }
}

/// Lanes of the pass: lane k takes the rules whose first-four-inputs index i = k (mod 4).
pub(super) const LANES: usize = 4;

/// Four f64 lanes and the two operations of the fused pass; each implementation does the same
/// IEEE multiplications and additions lane by lane (no FMA), so they give the same bits.
pub(super) trait Lanes: Copy {
    fn load(a: &[f64; LANES]) -> Self;
    fn store(self, a: &mut [f64; LANES]);
    fn splat(x: f64) -> Self;
    fn add(self, o: Self) -> Self;
    fn mul(self, o: Self) -> Self;
    fn array(self) -> [f64; LANES];
}

/// The portable lanes: the baseline path off x86-64 (and, in the tests, a third witness of the
/// same arithmetic).
#[cfg_attr(all(target_arch = "x86_64", not(test)), allow(dead_code))]
#[derive(Clone, Copy)]
struct Plain([f64; LANES]);

impl Lanes for Plain {
    #[inline(always)]
    fn load(a: &[f64; LANES]) -> Self {
        Plain(*a)
    }
    #[inline(always)]
    fn store(self, a: &mut [f64; LANES]) {
        *a = self.0;
    }
    #[inline(always)]
    fn splat(x: f64) -> Self {
        Plain([x; LANES])
    }
    #[inline(always)]
    fn add(self, o: Self) -> Self {
        Plain(std::array::from_fn(|k| self.0[k] + o.0[k]))
    }
    #[inline(always)]
    fn mul(self, o: Self) -> Self {
        Plain(std::array::from_fn(|k| self.0[k] * o.0[k]))
    }
    #[inline(always)]
    fn array(self) -> [f64; LANES] {
        self.0
    }
}

/// Two SSE2 registers (every x86-64 host has SSE2).
#[cfg(target_arch = "x86_64")]
#[derive(Clone, Copy)]
struct Sse2([std::arch::x86_64::__m128d; 2]);

#[cfg(target_arch = "x86_64")]
impl Lanes for Sse2 {
    #[inline(always)]
    fn load(a: &[f64; LANES]) -> Self {
        use std::arch::x86_64::_mm_loadu_pd;
        // SAFETY: SSE2 is part of x86-64; the two loads read a[0..2] and a[2..4].
        unsafe { Sse2([_mm_loadu_pd(a.as_ptr()), _mm_loadu_pd(a.as_ptr().add(2))]) }
    }
    #[inline(always)]
    fn store(self, a: &mut [f64; LANES]) {
        use std::arch::x86_64::_mm_storeu_pd;
        // SAFETY: as in load, for writing.
        unsafe {
            _mm_storeu_pd(a.as_mut_ptr(), self.0[0]);
            _mm_storeu_pd(a.as_mut_ptr().add(2), self.0[1]);
        }
    }
    #[inline(always)]
    fn splat(x: f64) -> Self {
        // SAFETY: SSE2 is part of x86-64.
        let v = unsafe { std::arch::x86_64::_mm_set1_pd(x) };
        Sse2([v, v])
    }
    #[inline(always)]
    fn add(self, o: Self) -> Self {
        use std::arch::x86_64::_mm_add_pd;
        // SAFETY: SSE2 is part of x86-64.
        unsafe { Sse2([_mm_add_pd(self.0[0], o.0[0]), _mm_add_pd(self.0[1], o.0[1])]) }
    }
    #[inline(always)]
    fn mul(self, o: Self) -> Self {
        use std::arch::x86_64::_mm_mul_pd;
        // SAFETY: SSE2 is part of x86-64.
        unsafe { Sse2([_mm_mul_pd(self.0[0], o.0[0]), _mm_mul_pd(self.0[1], o.0[1])]) }
    }
    #[inline(always)]
    fn array(self) -> [f64; LANES] {
        let mut a = [0.0; LANES];
        self.store(&mut a);
        a
    }
}

/// One AVX register; only made inside [`fused_avx2`], on a host with AVX2.
#[cfg(target_arch = "x86_64")]
#[derive(Clone, Copy)]
struct Avx(std::arch::x86_64::__m256d);

#[cfg(target_arch = "x86_64")]
impl Lanes for Avx {
    #[inline(always)]
    fn load(a: &[f64; LANES]) -> Self {
        // SAFETY: reads a[0..4]; AVX is there (only fused_avx2 instantiates this).
        Avx(unsafe { std::arch::x86_64::_mm256_loadu_pd(a.as_ptr()) })
    }
    #[inline(always)]
    fn store(self, a: &mut [f64; LANES]) {
        // SAFETY: writes a[0..4]; as in load.
        unsafe { std::arch::x86_64::_mm256_storeu_pd(a.as_mut_ptr(), self.0) }
    }
    #[inline(always)]
    fn splat(x: f64) -> Self {
        // SAFETY: as in load.
        Avx(unsafe { std::arch::x86_64::_mm256_set1_pd(x) })
    }
    #[inline(always)]
    fn add(self, o: Self) -> Self {
        // SAFETY: as in load.
        Avx(unsafe { std::arch::x86_64::_mm256_add_pd(self.0, o.0) })
    }
    #[inline(always)]
    fn mul(self, o: Self) -> Self {
        // SAFETY: as in load.
        Avx(unsafe { std::arch::x86_64::_mm256_mul_pd(self.0, o.0) })
    }
    #[inline(always)]
    fn array(self) -> [f64; LANES] {
        let mut a = [0.0; LANES];
        self.store(&mut a);
        a
    }
}

/// A pending adaptation step (19) of both systems, as theta <- theta keep + gain xi.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Step {
    pub keep: [f64; 2],
    pub gain: [f64; 2],
}

/// What the pass reads and writes: the parameters (theta1[l6][l5][i], theta2[l5][i]), the
/// old basis's factors (p4 and n5, n6 of the last evaluation) and the new p4 and n5.
pub(super) struct Pass<'a> {
    pub theta1: &'a mut [[Block; SETS]; SETS],
    pub theta2: &'a mut [Block; SETS],
    pub old: (&'a Block, [f64; SETS], [f64; SETS]),
    pub new: (&'a Block, [f64; SETS]),
}

/// The pass on `path`: the pending `step` (if any) applied with the old basis, then the sums
/// [sum over rules of theta1[m] xi_2 for m = 0, 1, 2, and of theta2 xi_2] with the new xi_2.
pub(super) fn pass(path: Path, p: Pass, step: Option<Step>) -> [f64; 4] {
    match path {
        #[cfg(target_arch = "x86_64")]
        Path::Avx2 if Path::Avx2.available() => {
            // SAFETY: the host has AVX2 (checked just above).
            unsafe { pass_avx2(p, step) }
        }
        _ => pass_baseline(p, step),
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx,avx2")]
fn pass_avx2(p: Pass, step: Option<Step>) -> [f64; 4] {
    match step {
        Some(s) => fused::<Avx, true>(p, s),
        None => fused::<Avx, false>(p, NO_STEP),
    }
}

/// The baseline path: SSE2 on x86-64, plain lanes elsewhere.
fn pass_baseline(p: Pass, step: Option<Step>) -> [f64; 4] {
    #[cfg(target_arch = "x86_64")]
    type V = Sse2;
    #[cfg(not(target_arch = "x86_64"))]
    type V = Plain;
    match step {
        Some(s) => fused::<V, true>(p, s),
        None => fused::<V, false>(p, NO_STEP),
    }
}

/// The pass on plain lanes, whatever the host (for the tests).
#[cfg(test)]
pub(super) fn pass_plain(p: Pass, step: Option<Step>) -> [f64; 4] {
    match step {
        Some(s) => fused::<Plain, true>(p, s),
        None => fused::<Plain, false>(p, NO_STEP),
    }
}

const NO_STEP: Step = Step {
    keep: [1.0; 2],
    gain: [0.0; 2],
};

fn chunk(a: &Block, i0: usize) -> &[f64; LANES] {
    a[i0..i0 + LANES].try_into().expect("a whole chunk")
}

fn chunk_mut(a: &mut Block, i0: usize) -> &mut [f64; LANES] {
    (&mut a[i0..i0 + LANES]).try_into().expect("a whole chunk")
}

/// The fused pass, for every block l5 and every chunk of four i: xi_old = p4_old n5_old[l5],
/// xi_new = p4_new n5_new[l5]; with `FLUSH`, theta1[m] <- theta1[m] keep1 + gain1 (xi_old
/// n6_old[m]) and theta2 <- theta2 keep2 + gain2 xi_old; then acc[m] += theta1[m] xi_new and
/// acc[3] += theta2 xi_new. The sums run over l5, then i, per lane; the lanes are added as
/// (l0 + l1) + (l2 + l3). The padding (i >= 81) has p4 = 0 and theta = 0, so it adds 0.
#[inline(always)]
fn fused<V: Lanes, const FLUSH: bool>(p: Pass, s: Step) -> [f64; 4] {
    let (p4_old, n5_old, n6_old) = p.old;
    let (p4_new, n5_new) = p.new;
    let [keep1, keep2] = s.keep.map(V::splat);
    let [gain1, gain2] = s.gain.map(V::splat);
    let n6_old = n6_old.map(V::splat);
    let mut acc = [V::splat(0.0); 4];
    for l5 in 0..SETS {
        let (no, nn) = (V::splat(n5_old[l5]), V::splat(n5_new[l5]));
        for i0 in (0..p4_new.len()).step_by(LANES) {
            let xo = V::load(chunk(p4_old, i0)).mul(no);
            let xn = V::load(chunk(p4_new, i0)).mul(nn);
            for m in 0..SETS {
                let slot = chunk_mut(&mut p.theta1[m][l5], i0);
                let mut t = V::load(slot);
                if FLUSH {
                    t = t.mul(keep1).add(gain1.mul(xo.mul(n6_old[m])));
                    t.store(slot);
                }
                acc[m] = acc[m].add(t.mul(xn));
            }
            let slot = chunk_mut(&mut p.theta2[l5], i0);
            let mut t = V::load(slot);
            if FLUSH {
                t = t.mul(keep2).add(gain2.mul(xo));
                t.store(slot);
            }
            acc[3] = acc[3].add(t.mul(xn));
        }
    }
    acc.map(|a| {
        let a = a.array();
        (a[0] + a[1]) + (a[2] + a[3])
    })
}
