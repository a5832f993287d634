//! The f32 kernels of every network ([`crate::QNetwork`], its convolutional
//! front-end, [`crate::GruNetwork`]) and of the optimiser, with the instruction
//! set chosen at run time ([`KernelPath`]).
//!
//! # The ordering rule
//! Every sum of products is computed as a chain of fused multiply-adds
//! (`acc = c.mul_add(x, acc)`, one rounding per term) that runs over its terms in
//! one fixed order, given by the caller: a layer's inputs ascending, or the
//! samples of a batch in order. A kernel vectorises *across independent
//! outputs* (`acc[k] = c.mul_add(row[k], acc[k])` for the `k` of one block),
//! never across the terms of one sum, and it never reassociates. So every output
//! receives the same IEEE operations in the same order whether it sits in a
//! 16-lane AVX-512 register, an 8-lane AVX2 register or a scalar, and the results
//! are bit-identical on every [`KernelPath`] and every machine. The only other
//! float operations (ReLU, square root, division, the GRU's `exp`) are
//! element-wise and correctly rounded, so the same holds for them.
//!
//! Terms with an exactly zero factor may be skipped (`NonZeros`); which ones
//! depends only on the data, never on the path.
//!
//! # Run-time dispatch
//! A network's forward pass, its backward pass and the optimiser's update each
//! check the active path once ([`active_path`]) and run their whole body inside
//! a function compiled for that path's target features (`with_simd!`), handing
//! a zero-sized token of the instruction set (`Simd`: AVX-512, AVX2 + FMA, or
//! the portable one-lane `Scalar`) down to the kernels below, which are
//! `#[inline(always)]` and so compiled for those features too. The portable
//! path is the same code compiled for the build's baseline: on x86-64 without
//! FMA, `f32::mul_add` is a call to the C library's exact `fmaf` (same bits,
//! about 20 times slower); on aarch64 it is the native `fmla`.
//!
//! # Storage
//! The kernels' big buffers (parameters, gradients, the optimiser's state,
//! activations) are [`Floats`], whose first value sits on a 64-byte boundary,
//! so that a layer whose rows are a multiple of 16 values wide loads every
//! vector from one cache line. (A `Vec<f32>` is 16-byte aligned: every
//! AVX-512 load from it spans two lines. `learn_profile` under a global
//! allocator that aligned every allocation to 64 bytes ran `best`'s learning
//! step 4-19% faster, four alternated pairs on a Zen 5 EPYC, with the same
//! loss sum.) Alignment changes no value.

use std::cell::Cell;
use std::sync::atomic::{AtomicU8, Ordering};

/// A growable run of `f32` whose first value is 64-byte aligned (see the
/// module doc's "Storage"); it derefs to `[f32]`.
#[derive(Clone, PartialEq)]
pub struct Floats(aligned_vec::AVec<f32, aligned_vec::ConstAlign<64>>);

impl Floats {
    /// `n` zeros.
    pub fn zeros(n: usize) -> Floats {
        let mut f = Floats::default();
        f.resize(n, 0.0);
        f
    }

    /// A copy of `values`.
    pub fn from_slice(values: &[f32]) -> Floats {
        Floats(aligned_vec::AVec::from_slice(64, values))
    }

    /// Shortens it to `n` values, or extends it with copies of `value`.
    pub fn resize(&mut self, n: usize, value: f32) {
        let len = self.0.len();
        if n <= len {
            self.0.truncate(n);
        } else {
            // copies of a block, not a push per value (a loop of pushes made
            // a 256-value resize cost as much as the layer it was for)
            self.0.reserve(n - len);
            let block = [value; 64];
            while self.0.len() < n {
                let k = (n - self.0.len()).min(64);
                self.0.extend_from_slice(&block[..k]);
            }
        }
    }

    /// Removes every value (keeping the allocation).
    pub fn clear(&mut self) {
        self.0.clear();
    }

    /// Appends `values`.
    pub fn extend_from_slice(&mut self, values: &[f32]) {
        self.0.extend_from_slice(values);
    }
}

impl Default for Floats {
    fn default() -> Floats {
        Floats(aligned_vec::AVec::new(64))
    }
}

impl std::ops::Deref for Floats {
    type Target = [f32];
    fn deref(&self) -> &[f32] {
        &self.0
    }
}

impl std::ops::DerefMut for Floats {
    fn deref_mut(&mut self) -> &mut [f32] {
        &mut self.0
    }
}

impl std::fmt::Debug for Floats {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_list().entries(self.iter()).finish()
    }
}

impl From<Vec<f32>> for Floats {
    fn from(v: Vec<f32>) -> Floats {
        Floats::from_slice(&v)
    }
}

impl FromIterator<f32> for Floats {
    fn from_iter<I: IntoIterator<Item = f32>>(iter: I) -> Floats {
        Floats(aligned_vec::AVec::from_iter(64, iter))
    }
}

/// An instruction set the kernels can run on.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum KernelPath {
    /// x86-64 with AVX-512F (16 lanes of f32) and all of [`KernelPath::Avx2Fma`].
    Avx512,
    /// x86-64 with AVX2 and FMA (8 lanes), and the bit instructions POPCNT,
    /// BMI1, BMI2 and LZCNT.
    Avx2Fma,
    /// The build's baseline instruction set, `f32::mul_add` as compiled there.
    Portable,
}

impl KernelPath {
    /// Every path, fastest first.
    pub const ALL: [KernelPath; 3] = [
        KernelPath::Avx512,
        KernelPath::Avx2Fma,
        KernelPath::Portable,
    ];

    /// The name used in `version.json` and by [`KernelPath::from_name`]:
    /// `avx512`, `avx2-fma` or `portable`.
    pub fn name(self) -> &'static str {
        match self {
            KernelPath::Avx512 => "avx512",
            KernelPath::Avx2Fma => "avx2-fma",
            KernelPath::Portable => "portable",
        }
    }

    /// The path called `name` ([`KernelPath::name`]).
    pub fn from_name(name: &str) -> Option<KernelPath> {
        KernelPath::ALL.into_iter().find(|p| p.name() == name)
    }

    /// True when this machine can run the path.
    pub fn is_supported(self) -> bool {
        match self {
            #[cfg(target_arch = "x86_64")]
            KernelPath::Avx512 => {
                std::arch::is_x86_feature_detected!("avx512f") && KernelPath::Avx2Fma.is_supported()
            }
            // with the bit instructions every AVX2 core has (population
            // count, trailing zeros, lowest bit cleared), which the bit sets
            // of non-zero terms use
            #[cfg(target_arch = "x86_64")]
            KernelPath::Avx2Fma => {
                std::arch::is_x86_feature_detected!("avx2")
                    && std::arch::is_x86_feature_detected!("fma")
                    && std::arch::is_x86_feature_detected!("popcnt")
                    && std::arch::is_x86_feature_detected!("bmi1")
                    && std::arch::is_x86_feature_detected!("bmi2")
                    && std::arch::is_x86_feature_detected!("lzcnt")
            }
            KernelPath::Portable => true,
            #[cfg(not(target_arch = "x86_64"))]
            _ => false,
        }
    }

    /// The paths this machine supports, fastest first (always ends with
    /// [`KernelPath::Portable`]).
    pub fn supported() -> Vec<KernelPath> {
        KernelPath::ALL
            .into_iter()
            .filter(|p| p.is_supported())
            .collect()
    }

    /// The fastest path this machine supports.
    pub fn detect() -> KernelPath {
        KernelPath::supported()[0]
    }

    fn code(self) -> u8 {
        self as u8 + 1
    }

    fn from_code(c: u8) -> Option<KernelPath> {
        KernelPath::ALL.get((c as usize).checked_sub(1)?).copied()
    }
}

impl std::fmt::Display for KernelPath {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// The process-wide path (0: not chosen yet, detect on first use).
static DEFAULT: AtomicU8 = AtomicU8::new(0);

thread_local! {
    /// A path forced on this thread by [`with_path`].
    static FORCED: Cell<Option<KernelPath>> = const { Cell::new(None) };
}

/// The path the kernels run on in this thread: the one forced by [`with_path`],
/// else the process-wide one ([`set_default_path`]), else the fastest supported.
#[inline]
pub fn active_path() -> KernelPath {
    if let Some(p) = FORCED.with(|f| f.get()) {
        return p;
    }
    match KernelPath::from_code(DEFAULT.load(Ordering::Relaxed)) {
        Some(p) => p,
        None => {
            let p = KernelPath::detect();
            DEFAULT.store(p.code(), Ordering::Relaxed);
            p
        }
    }
}

/// Sets the process-wide path (all threads without a forced one). Results do not
/// depend on it, only speed. Errors, changing nothing, when the machine does not
/// support `path`.
pub fn set_default_path(path: KernelPath) -> Result<(), crate::Error> {
    if !path.is_supported() {
        return Err(unsupported(path));
    }
    DEFAULT.store(path.code(), Ordering::Relaxed);
    Ok(())
}

/// Runs `f` with the kernels of this thread forced onto `path` (for tests and
/// benchmarks that compare paths). Errors when the machine does not support it.
pub fn with_path<R>(path: KernelPath, f: impl FnOnce() -> R) -> Result<R, crate::Error> {
    if !path.is_supported() {
        return Err(unsupported(path));
    }
    struct Restore(Option<KernelPath>);
    impl Drop for Restore {
        fn drop(&mut self) {
            FORCED.with(|f| f.set(self.0));
        }
    }
    let _restore = Restore(FORCED.with(|f| f.replace(Some(path))));
    Ok(f())
}

fn unsupported(path: KernelPath) -> crate::Error {
    let names: Vec<&str> = KernelPath::supported().iter().map(|p| p.name()).collect();
    crate::Error::Config(format!(
        "kernel path '{path}' is not supported by this machine (it supports {})",
        names.join(", ")
    ))
}

/// Runs `f` with the token of the active path, compiled for its features: the
/// way a network's whole forward or backward pass runs on one path with no
/// further dispatch inside. `f` and what it calls must be `#[inline(always)]`.
macro_rules! with_simd {
    (|$s:ident| $body:expr) => {
        match $crate::kernels::active_path() {
            #[cfg(target_arch = "x86_64")]
            $crate::kernels::KernelPath::Avx512 => $crate::kernels::run_avx512(
                #[inline(always)]
                |$s| $body,
            ),
            #[cfg(target_arch = "x86_64")]
            $crate::kernels::KernelPath::Avx2Fma => $crate::kernels::run_avx2(
                #[inline(always)]
                |$s| $body,
            ),
            _ => {
                let $s = $crate::kernels::Scalar;
                $body
            }
        }
    };
}
pub(crate) use with_simd;

/// Runs `f` with the AVX-512 token, compiled for AVX-512F, AVX2, FMA and the
/// bit instructions.
/// Panics if the machine lacks them (checked from a cached flag).
#[cfg(target_arch = "x86_64")]
#[inline(always)]
pub(crate) fn run_avx512<R>(f: impl FnOnce(x86::Avx512) -> R) -> R {
    assert!(
        KernelPath::Avx512.is_supported(),
        "AVX-512 path on a machine without it"
    );
    // SAFETY: the features were checked just above
    unsafe { with_avx512(x86::Avx512::new(), f) }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,avx2,fma,popcnt,bmi1,bmi2,lzcnt")]
unsafe fn with_avx512<R>(s: x86::Avx512, f: impl FnOnce(x86::Avx512) -> R) -> R {
    f(s)
}

/// Runs `f` with the AVX2 + FMA token, compiled for those features. Panics if
/// the machine lacks them (checked from a cached flag).
#[cfg(target_arch = "x86_64")]
#[inline(always)]
pub(crate) fn run_avx2<R>(f: impl FnOnce(x86::Avx2) -> R) -> R {
    assert!(
        KernelPath::Avx2Fma.is_supported(),
        "AVX2 path on a machine without it"
    );
    // SAFETY: the features were checked just above
    unsafe { with_avx2(x86::Avx2::new(), f) }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma,popcnt,bmi1,bmi2,lzcnt")]
unsafe fn with_avx2<R>(s: x86::Avx2, f: impl FnOnce(x86::Avx2) -> R) -> R {
    f(s)
}

/// Asks the cache for every 64-byte line of `data` ahead of its use (x86-64:
/// `prefetcht0`; a no-op elsewhere). It changes no value, only when the
/// memory arrives: the replay's minibatch rows are random records of a buffer
/// of tens of megabytes, and their misses, one row after another, were a fifth
/// of a learning step.
#[inline(always)]
pub(crate) fn prefetch<T>(data: &[T]) {
    #[cfg(target_arch = "x86_64")]
    {
        use std::arch::x86_64::{_mm_prefetch, _MM_HINT_T0};
        let (start, bytes) = (data.as_ptr() as usize, std::mem::size_of_val(data));
        if bytes == 0 {
            return;
        }
        let (first, last) = (start & !63, (start + bytes - 1) & !63);
        for line in (first..=last).step_by(64) {
            // SAFETY: prefetching never faults and reads nothing into the
            // program; SSE is part of the x86-64 baseline
            unsafe { _mm_prefetch::<_MM_HINT_T0>(line as *const i8) };
        }
    }
    #[cfg(not(target_arch = "x86_64"))]
    let _ = data;
}

/// A vector instruction set as a zero-sized token: vectors of [`Simd::LANES`]
/// f32 values with fused multiply-add. A token is only made where its
/// instructions are known to run (inside a function compiled for them, after
/// the run-time check), so its methods are safe.
pub(crate) trait Simd: Copy {
    /// A vector of `LANES` values.
    type V: Copy;
    /// Values per vector.
    const LANES: usize;
    /// Every lane `v`.
    fn splat(self, v: f32) -> Self::V;
    /// The first `LANES` values of `src` (which holds at least that many).
    fn load(self, src: &[f32]) -> Self::V;
    /// Writes `v` to the first `LANES` values of `dst`.
    fn store(self, dst: &mut [f32], v: Self::V);
    /// `a * b + c`, one rounding per lane.
    fn fma(self, a: Self::V, b: Self::V, c: Self::V) -> Self::V;
    /// Bit `i` set where lane `i` of `v` is not zero (NaN counts as not zero).
    fn nonzero_bits(self, v: Self::V) -> u32;
    /// `out[k] = table[codes[k]]` (same lengths). `small`: every code is
    /// below 16, so the AVX-512 path looks 16 codes up with one permute.
    #[inline(always)]
    fn lookup(self, table: &[f32; 256], small: bool, codes: &[u8], out: &mut [f32]) {
        let _ = small;
        for (o, &c) in out.iter_mut().zip(codes) {
            *o = table[c as usize];
        }
    }
    /// A vector of 4 values (the Q-values of one sample).
    type V4: Copy;
    /// Every lane of a 4-vector `v`.
    fn splat4(self, v: f32) -> Self::V4;
    /// The first 4 values of `src`.
    fn load4(self, src: &[f32]) -> Self::V4;
    /// Writes `v` to the first 4 values of `dst`.
    fn store4(self, dst: &mut [f32], v: Self::V4);
    /// `a * b + c` on 4-vectors, one rounding per lane.
    fn fma4(self, a: Self::V4, b: Self::V4, c: Self::V4) -> Self::V4;
    /// A layer of 4 outputs ([`narrow_in`]) for the first samples of the
    /// batch, several in one vector where the token has such vectors
    /// ([`narrow_quads_in`]); returns how many samples it computed (none by
    /// default).
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    fn narrow_quads(
        self,
        _x: &[f32],
        _nin: usize,
        _batch: usize,
        _w: &[f32],
        _bias: &[f32],
        _out: &mut [f32],
    ) -> usize {
        0
    }
}

/// A token whose vectors hold `LANES / 4` quads of 4 lanes: the 4 Q-values of
/// `LANES / 4` samples in one vector.
pub(crate) trait Quads: Simd {
    /// Quad `q` holds `x[(row + q) * stride + col..][..4]`.
    ///
    /// # Safety
    /// Those values are in bounds for every quad `q < LANES / 4` (unchecked:
    /// with a check of each row's four values, the layer's machine code kept
    /// its sums on the stack instead of in registers).
    unsafe fn load_quads(self, x: &[f32], stride: usize, row: usize, col: usize) -> Self::V;
    /// Every lane of quad `q` holds lane `IMM & 3` of quad `q` of `v` (`IMM`
    /// repeats that 2-bit number four times: 0x00, 0x55, 0xaa or 0xff).
    fn quad_lane<const IMM: i32>(self, v: Self::V) -> Self::V;
    /// Every quad holds `src[..4]`.
    fn repeat4(self, src: &[f32]) -> Self::V;
}

/// [`Simd::narrow_quads`] on a token with quads: `out[b][j] = bias[j] + sum
/// over i of x[b][i] * W[i][j]` in ascending `i` (all terms, one fused
/// multiply-add each, as [`narrow_in`]), with the 4 outputs of `LANES / 4`
/// samples in each vector: each input's values are loaded four inputs at a
/// time and spread over their quads in registers, so a vector's fused
/// multiply-add does the work of `LANES / 4` of the 4-lane ones. Groups of 8
/// vectors, then single vectors; returns the samples done (the rest of the
/// batch, fewer than a vector's, is left to [`narrow_in`]). Needs `nin >= 4`.
#[inline(always)]
pub(crate) fn narrow_quads_in<S: Quads>(
    s: S,
    x: &[f32],
    nin: usize,
    batch: usize,
    w: &[f32],
    bias: &[f32],
    out: &mut [f32],
) -> usize {
    if nin < 4 || bias.len() != 4 {
        return 0;
    }
    assert!(x.len() >= batch * nin && w.len() >= nin * 4 && out.len() >= batch * 4);
    let q = S::LANES / 4;
    let mut b0 = 0;
    while b0 + 8 * q <= batch {
        quads_group::<S, 8>(s, x, nin, w, bias, out, b0);
        b0 += 8 * q;
    }
    while b0 + q <= batch {
        quads_group::<S, 1>(s, x, nin, w, bias, out, b0);
        b0 += q;
    }
    b0
}

/// [`narrow_quads_in`] for the `G * LANES / 4` samples from `b0` on.
#[inline(always)]
fn quads_group<S: Quads, const G: usize>(
    s: S,
    x: &[f32],
    nin: usize,
    w: &[f32],
    bias: &[f32],
    out: &mut [f32],
    b0: usize,
) {
    let q = S::LANES / 4;
    // the rows of every quad below, whole
    assert!((b0 + G * q) * nin <= x.len());
    let mut acc = [s.repeat4(bias); G];
    let mut i = 0;
    while i + 4 <= nin {
        let wr = [
            s.repeat4(&w[i * 4..]),
            s.repeat4(&w[(i + 1) * 4..]),
            s.repeat4(&w[(i + 2) * 4..]),
            s.repeat4(&w[(i + 3) * 4..]),
        ];
        for (g, a) in acc.iter_mut().enumerate() {
            // SAFETY: rows below `b0 + G * q` (asserted), `i + 4 <= nin`
            let xv = unsafe { s.load_quads(x, nin, b0 + g * q, i) };
            *a = s.fma(s.quad_lane::<0x00>(xv), wr[0], *a);
            *a = s.fma(s.quad_lane::<0x55>(xv), wr[1], *a);
            *a = s.fma(s.quad_lane::<0xaa>(xv), wr[2], *a);
            *a = s.fma(s.quad_lane::<0xff>(xv), wr[3], *a);
        }
        i += 4;
    }
    // the last inputs one at a time, each as the last lane of the four
    // values ending at it
    while i < nin {
        let wi = s.repeat4(&w[i * 4..]);
        for (g, a) in acc.iter_mut().enumerate() {
            // SAFETY: as above, `i - 3 + 4 <= nin`
            let xv = unsafe { s.load_quads(x, nin, b0 + g * q, i - 3) };
            *a = s.fma(s.quad_lane::<0xff>(xv), wi, *a);
        }
        i += 1;
    }
    // the outputs of consecutive samples are consecutive
    for (g, a) in acc.iter().enumerate() {
        s.store(&mut out[(b0 + g * q) * 4..], *a);
    }
}

/// The portable token: one lane, `f32::mul_add`.
#[derive(Clone, Copy)]
pub(crate) struct Scalar;

impl Simd for Scalar {
    type V = f32;
    const LANES: usize = 1;
    #[inline(always)]
    fn splat(self, v: f32) -> f32 {
        v
    }
    #[inline(always)]
    fn load(self, src: &[f32]) -> f32 {
        src[0]
    }
    #[inline(always)]
    fn store(self, dst: &mut [f32], v: f32) {
        dst[0] = v;
    }
    #[inline(always)]
    fn fma(self, a: f32, b: f32, c: f32) -> f32 {
        a.mul_add(b, c)
    }
    #[inline(always)]
    fn nonzero_bits(self, v: f32) -> u32 {
        (v != 0.0) as u32
    }
    type V4 = [f32; 4];
    #[inline(always)]
    fn splat4(self, v: f32) -> [f32; 4] {
        [v; 4]
    }
    #[inline(always)]
    fn load4(self, src: &[f32]) -> [f32; 4] {
        [src[0], src[1], src[2], src[3]]
    }
    #[inline(always)]
    fn store4(self, dst: &mut [f32], v: [f32; 4]) {
        dst[..4].copy_from_slice(&v);
    }
    #[inline(always)]
    fn fma4(self, a: [f32; 4], b: [f32; 4], c: [f32; 4]) -> [f32; 4] {
        [
            a[0].mul_add(b[0], c[0]),
            a[1].mul_add(b[1], c[1]),
            a[2].mul_add(b[2], c[2]),
            a[3].mul_add(b[3], c[3]),
        ]
    }
}

#[cfg(target_arch = "x86_64")]
pub(crate) mod x86 {
    use super::{narrow_quads_in, Quads, Simd};
    use std::arch::x86_64::*;

    /// AVX-512F: 16 lanes. Made only where `KernelPath::Avx512` is supported.
    #[derive(Clone, Copy)]
    pub(crate) struct Avx512(());

    /// AVX2 + FMA: 8 lanes. Made only where `KernelPath::Avx2Fma` is supported.
    #[derive(Clone, Copy)]
    pub(crate) struct Avx2(());

    impl Avx512 {
        /// SAFETY: the caller has checked `KernelPath::Avx512.is_supported()`.
        #[inline(always)]
        pub(crate) unsafe fn new() -> Avx512 {
            Avx512(())
        }
    }

    impl Avx2 {
        /// SAFETY: the caller has checked `KernelPath::Avx2Fma.is_supported()`.
        #[inline(always)]
        pub(crate) unsafe fn new() -> Avx2 {
            Avx2(())
        }
    }

    /// The 4-lane (SSE + FMA) Q-value vectors, the same for both x86 tokens.
    macro_rules! v4_sse {
        () => {
            type V4 = __m128;
            #[inline(always)]
            fn splat4(self, v: f32) -> __m128 {
                // SAFETY: SSE is part of x86-64
                unsafe { _mm_set1_ps(v) }
            }
            #[inline(always)]
            fn load4(self, src: &[f32]) -> __m128 {
                let src = &src[..4];
                // SAFETY: 4 values in bounds
                unsafe { _mm_loadu_ps(src.as_ptr()) }
            }
            #[inline(always)]
            fn store4(self, dst: &mut [f32], v: __m128) {
                let dst = &mut dst[..4];
                // SAFETY: 4 values in bounds
                unsafe { _mm_storeu_ps(dst.as_mut_ptr(), v) }
            }
            #[inline(always)]
            fn fma4(self, a: __m128, b: __m128, c: __m128) -> __m128 {
                // SAFETY: the token exists only where FMA runs
                unsafe { _mm_fmadd_ps(a, b, c) }
            }
        };
    }

    /// [`Simd::narrow_quads`] by [`narrow_quads_in`], for both x86 tokens.
    macro_rules! narrow_quads {
        () => {
            #[inline(always)]
            fn narrow_quads(
                self,
                x: &[f32],
                nin: usize,
                batch: usize,
                w: &[f32],
                bias: &[f32],
                out: &mut [f32],
            ) -> usize {
                narrow_quads_in(self, x, nin, batch, w, bias, out)
            }
        };
    }

    impl Simd for Avx512 {
        type V = __m512;
        const LANES: usize = 16;
        #[inline(always)]
        fn splat(self, v: f32) -> __m512 {
            // SAFETY: the token exists only where AVX-512F runs
            unsafe { _mm512_set1_ps(v) }
        }
        #[inline(always)]
        fn load(self, src: &[f32]) -> __m512 {
            let src = &src[..16];
            // SAFETY: 16 values in bounds; AVX-512F runs (as above)
            unsafe { _mm512_loadu_ps(src.as_ptr()) }
        }
        #[inline(always)]
        fn store(self, dst: &mut [f32], v: __m512) {
            let dst = &mut dst[..16];
            // SAFETY: as for `load`
            unsafe { _mm512_storeu_ps(dst.as_mut_ptr(), v) }
        }
        #[inline(always)]
        fn fma(self, a: __m512, b: __m512, c: __m512) -> __m512 {
            // SAFETY: as for `splat`
            unsafe { _mm512_fmadd_ps(a, b, c) }
        }
        #[inline(always)]
        fn nonzero_bits(self, v: __m512) -> u32 {
            // SAFETY: as for `splat`; unordered (NaN) compares as not equal
            unsafe { _mm512_cmp_ps_mask::<_CMP_NEQ_UQ>(v, _mm512_setzero_ps()) as u32 }
        }
        #[inline(always)]
        fn lookup(self, table: &[f32; 256], small: bool, codes: &[u8], out: &mut [f32]) {
            let n = out.len().min(codes.len());
            let mut k = 0;
            if small {
                // SAFETY: AVX-512F runs (as for `splat`); 16 table values, and
                // each 16 codes and outputs in bounds (`k + 16 <= n`)
                unsafe {
                    let t = _mm512_loadu_ps(table.as_ptr());
                    while k + 16 <= n {
                        let c = _mm_loadu_si128(codes[k..k + 16].as_ptr().cast());
                        let v = _mm512_permutexvar_ps(_mm512_cvtepu8_epi32(c), t);
                        _mm512_storeu_ps(out[k..k + 16].as_mut_ptr(), v);
                        k += 16;
                    }
                }
            }
            for (o, &c) in out[k..n].iter_mut().zip(&codes[k..n]) {
                *o = table[c as usize];
            }
        }
        v4_sse!();
        narrow_quads!();
    }

    impl Quads for Avx512 {
        #[inline(always)]
        unsafe fn load_quads(self, x: &[f32], stride: usize, row: usize, col: usize) -> __m512 {
            let at = |k: usize| x.as_ptr().add((row + k) * stride + col);
            // SAFETY: the caller keeps the 4 values of each row in bounds;
            // AVX-512F runs
            unsafe {
                let v = _mm512_castps128_ps512(_mm_loadu_ps(at(0)));
                let v = _mm512_insertf32x4::<1>(v, _mm_loadu_ps(at(1)));
                let v = _mm512_insertf32x4::<2>(v, _mm_loadu_ps(at(2)));
                _mm512_insertf32x4::<3>(v, _mm_loadu_ps(at(3)))
            }
        }
        #[inline(always)]
        fn quad_lane<const IMM: i32>(self, v: __m512) -> __m512 {
            // SAFETY: AVX-512F runs
            unsafe { _mm512_permute_ps::<IMM>(v) }
        }
        #[inline(always)]
        fn repeat4(self, src: &[f32]) -> __m512 {
            let src = &src[..4];
            // SAFETY: 4 values in bounds; AVX-512F runs
            unsafe { _mm512_broadcast_f32x4(_mm_loadu_ps(src.as_ptr())) }
        }
    }

    impl Simd for Avx2 {
        type V = __m256;
        const LANES: usize = 8;
        #[inline(always)]
        fn splat(self, v: f32) -> __m256 {
            // SAFETY: the token exists only where AVX2 and FMA run
            unsafe { _mm256_set1_ps(v) }
        }
        #[inline(always)]
        fn load(self, src: &[f32]) -> __m256 {
            let src = &src[..8];
            // SAFETY: 8 values in bounds; AVX runs (as above)
            unsafe { _mm256_loadu_ps(src.as_ptr()) }
        }
        #[inline(always)]
        fn store(self, dst: &mut [f32], v: __m256) {
            let dst = &mut dst[..8];
            // SAFETY: as for `load`
            unsafe { _mm256_storeu_ps(dst.as_mut_ptr(), v) }
        }
        #[inline(always)]
        fn fma(self, a: __m256, b: __m256, c: __m256) -> __m256 {
            // SAFETY: as for `splat`
            unsafe { _mm256_fmadd_ps(a, b, c) }
        }
        #[inline(always)]
        fn nonzero_bits(self, v: __m256) -> u32 {
            // SAFETY: as for `splat`; unordered (NaN) compares as not equal
            unsafe {
                let ne = _mm256_cmp_ps::<_CMP_NEQ_UQ>(v, _mm256_setzero_ps());
                _mm256_movemask_ps(ne) as u32
            }
        }
        v4_sse!();
        narrow_quads!();
    }

    impl Quads for Avx2 {
        #[inline(always)]
        unsafe fn load_quads(self, x: &[f32], stride: usize, row: usize, col: usize) -> __m256 {
            let at = |k: usize| x.as_ptr().add((row + k) * stride + col);
            // SAFETY: the caller keeps the 4 values of each row in bounds; AVX runs
            unsafe { _mm256_loadu2_m128(at(1), at(0)) }
        }
        #[inline(always)]
        fn quad_lane<const IMM: i32>(self, v: __m256) -> __m256 {
            // SAFETY: AVX runs
            unsafe { _mm256_permute_ps::<IMM>(v) }
        }
        #[inline(always)]
        fn repeat4(self, src: &[f32]) -> __m256 {
            let src = &src[..4];
            // SAFETY: 4 values in bounds; AVX runs
            unsafe {
                let l = _mm_loadu_ps(src.as_ptr());
                _mm256_set_m128(l, l)
            }
        }
    }
}

/// Where the sums of [`accumulate_in`] start.
#[derive(Clone, Copy, Debug)]
pub(crate) enum Start<'a> {
    /// From zero: `out` is overwritten.
    Zero,
    /// From these values (a layer's biases), `out.len()` of them: `out` is
    /// overwritten.
    From(&'a [f32]),
    /// From `out`'s own values: the terms are added to it.
    Current,
}

impl Start<'_> {
    /// The start of the vector of outputs from `j` on.
    #[inline(always)]
    fn vec<S: Simd>(self, s: S, out: &[f32], j: usize) -> S::V {
        match self {
            Start::Zero => s.splat(0.0),
            Start::From(b) => s.load(&b[j..]),
            Start::Current => s.load(&out[j..]),
        }
    }
}

/// `out[k] = start[k] + sum over terms (t, c) of c * mat[t * stride + k]`, the
/// terms in the order given, one fused multiply-add each; the outputs are held
/// in registers, four vectors at a time, across all the terms.
#[inline(always)]
pub(crate) fn accumulate_in<S: Simd, I>(
    s: S,
    out: &mut [f32],
    start: Start,
    terms: I,
    mat: &[f32],
    stride: usize,
) where
    I: Iterator<Item = (usize, f32)> + Clone,
{
    let (n, l) = (out.len(), S::LANES);
    let mut j = 0;
    while j + 4 * l <= n {
        block::<S, 4, I>(s, out, start, terms.clone(), mat, stride, j);
        j += 4 * l;
    }
    while j + l <= n {
        block::<S, 1, I>(s, out, start, terms.clone(), mat, stride, j);
        j += l;
    }
    // narrower than a vector (e.g. 8 conv filters on AVX-512): fixed-width
    // blocks the compiler vectorises as it can, then single outputs
    while j + 8 <= n {
        fixed_block::<8, I>(out, start, terms.clone(), mat, stride, j);
        j += 8;
    }
    while j + 4 <= n {
        fixed_block::<4, I>(out, start, terms.clone(), mat, stride, j);
        j += 4;
    }
    while j < n {
        block::<Scalar, 1, I>(Scalar, out, start, terms.clone(), mat, stride, j);
        j += 1;
    }
}

/// `N` outputs from `j` on across all the terms, as plain arrays.
#[inline(always)]
fn fixed_block<const N: usize, I>(
    out: &mut [f32],
    start: Start,
    terms: I,
    mat: &[f32],
    stride: usize,
    j: usize,
) where
    I: Iterator<Item = (usize, f32)>,
{
    let mut acc = [0.0f32; N];
    match start {
        Start::Zero => {}
        Start::From(b) => acc.copy_from_slice(&b[j..j + N]),
        Start::Current => acc.copy_from_slice(&out[j..j + N]),
    }
    for (t, c) in terms {
        let row: &[f32; N] = mat[t * stride + j..t * stride + j + N]
            .try_into()
            .expect("block in range");
        for k in 0..N {
            acc[k] = c.mul_add(row[k], acc[k]);
        }
    }
    out[j..j + N].copy_from_slice(&acc);
}

/// `R` vectors of outputs from `j` on, across all the terms.
#[inline(always)]
fn block<S: Simd, const R: usize, I>(
    s: S,
    out: &mut [f32],
    start: Start,
    terms: I,
    mat: &[f32],
    stride: usize,
    j: usize,
) where
    I: Iterator<Item = (usize, f32)>,
{
    let l = S::LANES;
    let mut acc = [s.splat(0.0); R];
    for (r, a) in acc.iter_mut().enumerate() {
        *a = start.vec(s, out, j + r * l);
    }
    for (t, c) in terms {
        let c = s.splat(c);
        let row = &mat[t * stride + j..t * stride + j + R * l];
        for (r, a) in acc.iter_mut().enumerate() {
            *a = s.fma(c, s.load(&row[r * l..]), *a);
        }
    }
    for (r, a) in acc.iter().enumerate() {
        s.store(&mut out[j + r * l..], *a);
    }
}

/// Two samples' sums of one layer at once, for latency: `out0 = start + sum
/// over terms0 of c * mat[t]` and the same for `out1`, each in its own order,
/// with both in flight together (bit for bit two [`accumulate_in`] calls). The
/// terms are a row's or a column's non-zero values read from bit sets as they
/// are summed ([`NonZeros::terms`], [`ByColumn::terms`]), without writing them
/// to lists first; their counts are known, so the loops test no list's end.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub(crate) fn accumulate_pair_counted_in<S: Simd>(
    s: S,
    out0: &mut [f32],
    out1: &mut [f32],
    start: Start,
    terms0: Counted,
    terms1: Counted,
    mat: &[f32],
    stride: usize,
) {
    let (n, l) = (out0.len(), S::LANES);
    assert_eq!(n, out1.len());
    // every term's row of `mat` is in bounds: the terms are below `limit`
    let limit = terms0.limit.max(terms1.limit);
    assert!(limit == 0 || mat.len() >= (limit - 1) * stride + n);
    let mut j = 0;
    while j + 4 * l <= n {
        let (mut a0, mut a1) = ([s.splat(0.0); 4], [s.splat(0.0); 4]);
        for r in 0..4 {
            a0[r] = start.vec(s, out0, j + r * l);
            a1[r] = start.vec(s, out1, j + r * l);
        }
        let (mut t0, mut t1) = (terms0.clone(), terms1.clone());
        // (a function, not a closure: see `add_row4`)
        #[inline(always)]
        fn add<S: Simd>(s: S, a: &mut [S::V; 4], (t, c): (usize, f32), mat: &[f32], at: usize) {
            // SAFETY: `t < limit` and `mat` holds `(limit - 1) * stride + n`
            // values from `j` back (asserted above), `4 * l <= n - j`
            let row = unsafe { mat.get_unchecked(t * at..t * at + 4 * S::LANES) };
            add_row4(s, a, c, row);
        }
        let m = &mat[j..];
        let common = t0.left.min(t1.left);
        for _ in 0..common {
            let (x0, x1) = (t0.next_known(), t1.next_known());
            add(s, &mut a0, x0, m, stride);
            add(s, &mut a1, x1, m, stride);
        }
        for _ in 0..t0.left {
            add(s, &mut a0, t0.next_known(), m, stride);
        }
        for _ in 0..t1.left {
            add(s, &mut a1, t1.next_known(), m, stride);
        }
        for r in 0..4 {
            s.store(&mut out0[j + r * l..], a0[r]);
            s.store(&mut out1[j + r * l..], a1[r]);
        }
        j += 4 * l;
    }
    if j < n {
        accumulate_in(
            s,
            &mut out0[j..],
            start_from(start, j),
            terms0,
            &mat[j..],
            stride,
        );
        accumulate_in(
            s,
            &mut out1[j..],
            start_from(start, j),
            terms1,
            &mat[j..],
            stride,
        );
    }
}

/// `a[r] += c * row[r * LANES..]` for the 4 vectors `r`, one fused
/// multiply-add each: one term of a pair of sums in
/// [`accumulate_pair_counted_in`] and in [`peak_fma_rows`]. (A function, not
/// a closure: a closure does not inherit the target features of the function
/// it is made in, and its vector intrinsics became calls, 3x slower.)
#[inline(always)]
fn add_row4<S: Simd>(s: S, a: &mut [S::V; 4], c: f32, row: &[f32]) {
    let c = s.splat(c);
    for (r, a) in a.iter_mut().enumerate() {
        *a = s.fma(c, s.load(&row[r * S::LANES..]), *a);
    }
}

/// `start` for the outputs from `j` on.
#[inline(always)]
fn start_from(start: Start, j: usize) -> Start {
    match start {
        Start::From(b) => Start::From(&b[j..]),
        other => other,
    }
}

/// `out[k] = c * row[k] + out[k]`, one fused multiply-add each.
#[inline(always)]
pub(crate) fn axpy_in<S: Simd>(s: S, out: &mut [f32], c: f32, row: &[f32]) {
    let (n, l) = (out.len().min(row.len()), S::LANES);
    let cv = s.splat(c);
    let mut k = 0;
    while k + l <= n {
        let v = s.fma(cv, s.load(&row[k..]), s.load(&out[k..]));
        s.store(&mut out[k..], v);
        k += l;
    }
    while k < n {
        out[k] = c.mul_add(row[k], out[k]);
        k += 1;
    }
}

/// Independent fused multiply-add chains in [`peak_fma`]: enough to cover the
/// latency of the FMA units on current x86 cores.
pub const PEAK_CHAINS: usize = 12;

/// The measurement kernel of the `agent/peak/fma` bench: [`PEAK_CHAINS`]
/// independent chains of `acc = acc * one + step` over full vectors of the
/// active path, `iterations` times; returns every lane of every chain summed
/// (each lane ends at exactly `iterations * step` while that stays below 16, a
/// check that the work was done) and the floating-point operations performed
/// (2 per lane and iteration). `one` must be 1; it is a parameter so that the
/// compiler cannot turn the multiply-add into an add.
pub fn peak_fma(iterations: u64, one: f32, step: f32) -> (f64, u64) {
    let mut out = (0.0, 0);
    match active_path() {
        #[cfg(target_arch = "x86_64")]
        // SAFETY: the path was checked to be supported when it was chosen
        KernelPath::Avx512 => unsafe { peak_fma_avx512(iterations, one, step, &mut out) },
        #[cfg(target_arch = "x86_64")]
        // SAFETY: as above
        KernelPath::Avx2Fma => unsafe { peak_fma_avx2(iterations, one, step, &mut out) },
        _ => peak_fma_in(Scalar, iterations, one, step, &mut out),
    }
    out
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,avx2,fma,popcnt,bmi1,bmi2,lzcnt")]
unsafe fn peak_fma_avx512(iterations: u64, one: f32, step: f32, out: &mut (f64, u64)) {
    // SAFETY: compiled for and called only on AVX-512F + AVX2 + FMA
    peak_fma_in(unsafe { x86::Avx512::new() }, iterations, one, step, out)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma,popcnt,bmi1,bmi2,lzcnt")]
unsafe fn peak_fma_avx2(iterations: u64, one: f32, step: f32, out: &mut (f64, u64)) {
    // SAFETY: compiled for and called only on AVX2 + FMA
    peak_fma_in(unsafe { x86::Avx2::new() }, iterations, one, step, out)
}

#[inline(always)]
fn peak_fma_in<S: Simd>(s: S, iterations: u64, one: f32, step: f32, out: &mut (f64, u64)) {
    let (one, step) = (s.splat(one), s.splat(step));
    let mut acc = [s.splat(0.0); PEAK_CHAINS];
    for _ in 0..iterations {
        for a in acc.iter_mut() {
            *a = s.fma(*a, one, step);
        }
    }
    let mut lanes = [0.0f32; 16];
    let mut sum = 0.0f64;
    for a in acc {
        s.store(&mut lanes, a);
        sum += lanes[..S::LANES].iter().map(|&v| v as f64).sum::<f64>();
    }
    *out = (sum, 2 * iterations * (PEAK_CHAINS * S::LANES) as u64);
}

/// Outputs per sum of [`peak_fma_rows`]: a 64-wide layer's.
pub const ROWS_WIDTH: usize = 64;

/// The terms of [`peak_fma_rows`]: pairs of rows of a matrix of `rows` rows
/// and their factors, checked once so that the kernel reads them unchecked.
#[derive(Clone, Debug)]
pub struct RowTerms {
    rows: usize,
    idx: Vec<u32>,
    vals: Vec<f32>,
}

impl RowTerms {
    /// Term `k` of sum `s` (0 or 1) is `vals[2 k + s]` times row `idx[2 k +
    /// s]`. Errors unless both have the same even length and every index is
    /// below `rows`.
    pub fn new(rows: usize, idx: Vec<u32>, vals: Vec<f32>) -> Result<RowTerms, crate::Error> {
        if idx.len() != vals.len() || !idx.len().is_multiple_of(2) {
            return Err(crate::Error::Config(format!(
                "row terms: {} indices and {} factors; give the same even number of each",
                idx.len(),
                vals.len()
            )));
        }
        if let Some(&i) = idx.iter().find(|&&i| i as usize >= rows) {
            return Err(crate::Error::Config(format!(
                "row terms: index {i} is past the matrix's {rows} rows"
            )));
        }
        Ok(RowTerms { rows, idx, vals })
    }

    /// Terms per sum.
    pub fn len(&self) -> usize {
        self.idx.len() / 2
    }

    /// Whether the sums have no terms.
    pub fn is_empty(&self) -> bool {
        self.idx.is_empty()
    }
}

/// The measurement kernel of the `agent/peak/fma-rows` bench: the rate of
/// [`peak_fma`]'s units when every fused multiply-add reads its row from
/// memory, as the wide layers' sums do. Two sums at once, as the wide
/// layers' pair loop (`accumulate_pair_counted_in`) runs a pair of samples:
/// output `j` of sum `s` (`out[s * ROWS_WIDTH + j]`) is the sum over `terms`'
/// `k` of factor `2 k + s` times value `j` of its row of `mat` (rows of
/// [`ROWS_WIDTH`] values), one chain per output in ascending `k`, four vectors
/// of each sum in flight. The terms come from lists of equal length, without
/// the bit sets' bookkeeping, so this bounds the pair loop's rate from above.
/// Returns the floating-point operations (2 per output and term).
///
/// Panics unless `mat` holds the terms' rows and `out` two sums.
pub fn peak_fma_rows(mat: &[f32], terms: &RowTerms, out: &mut [f32]) -> u64 {
    let w = ROWS_WIDTH;
    assert!(mat.len() >= terms.rows * w, "the terms' rows are in `mat`");
    assert_eq!(out.len(), 2 * w);
    with_simd!(|simd| peak_fma_rows_in(simd, mat, &terms.idx, &terms.vals, out));
    2 * (terms.idx.len() * w) as u64
}

#[inline(always)]
fn peak_fma_rows_in<S: Simd>(s: S, mat: &[f32], idx: &[u32], vals: &[f32], out: &mut [f32]) {
    let (w, l) = (ROWS_WIDTH, S::LANES);
    let (out0, out1) = out.split_at_mut(w);
    // ROWS_WIDTH is a multiple of 4 vectors on every path
    for j in (0..w).step_by(4 * l) {
        let (mut a0, mut a1) = ([s.splat(0.0); 4], [s.splat(0.0); 4]);
        for (t, c) in idx.chunks_exact(2).zip(vals.chunks_exact(2)) {
            let (r0, r1) = (t[0] as usize * w + j, t[1] as usize * w + j);
            // SAFETY: every index is a row of `mat` (checked by `RowTerms::new`
            // and `peak_fma_rows`), and `j + 4 * l <= w`
            let (m0, m1) = unsafe {
                (
                    mat.get_unchecked(r0..r0 + 4 * l),
                    mat.get_unchecked(r1..r1 + 4 * l),
                )
            };
            add_row4(s, &mut a0, c[0], m0);
            add_row4(s, &mut a1, c[1], m1);
        }
        for r in 0..4 {
            s.store(&mut out0[j + r * l..], a0[r]);
            s.store(&mut out1[j + r * l..], a1[r]);
        }
    }
}

/// `sum_k a[k] * b[k]`, in ascending `k`, one fused multiply-add each (a single
/// chain, so never vectorised).
#[inline(always)]
pub(crate) fn dot(a: &[f32], b: &[f32]) -> f32 {
    let mut s = 0.0f32;
    for (&x, &y) in a.iter().zip(b) {
        s = x.mul_add(y, s);
    }
    s
}

/// `out = src^T`, `src` being `rows x cols` row-major.
#[inline(always)]
pub(crate) fn transpose(src: &[f32], rows: usize, cols: usize, out: &mut [f32]) {
    let n = rows * cols;
    let (src, out) = (&src[..n], &mut out[..n]);
    // the Q-value layer's 4 columns (or rows) as four slices walked
    // together, which the compiler vectorises (an index per value, with its
    // bounds check: 3.4 times as long for the 64 x 4 and 4 x 64 transposes
    // of a 65-64-4 backward pass, about 170 ns a learning step on a Zen 5 EPYC)
    if cols == 4 {
        let (o0, rest) = out.split_at_mut(rows);
        let (o1, rest) = rest.split_at_mut(rows);
        let (o2, o3) = rest.split_at_mut(rows);
        let outs = o0.iter_mut().zip(o1).zip(o2).zip(o3);
        for (q, (((a, b), c), d)) in src.chunks_exact(4).zip(outs) {
            (*a, *b, *c, *d) = (q[0], q[1], q[2], q[3]);
        }
    } else if rows == 4 {
        let (s0, rest) = src.split_at(cols);
        let (s1, rest) = rest.split_at(cols);
        let (s2, s3) = rest.split_at(cols);
        let srcs = s0.iter().zip(s1).zip(s2).zip(s3);
        for (q, (((a, b), c), d)) in out.chunks_exact_mut(4).zip(srcs) {
            q.copy_from_slice(&[*a, *b, *c, *d]);
        }
    } else {
        for r in 0..rows {
            for c in 0..cols {
                out[c * rows + r] = src[r * cols + c];
            }
        }
    }
}

/// `v = max(v, 0)` in place; NaN stays NaN, so that divergence is seen downstream.
#[inline(always)]
pub(crate) fn relu(v: &mut [f32]) {
    for x in v.iter_mut() {
        // a select, not a conditional store
        *x = if *x < 0.0 { 0.0 } else { *x };
    }
}

/// Zeroes the gradients `d` where the ReLU output `a` is not positive (or NaN).
#[inline(always)]
pub(crate) fn relu_mask(d: &mut [f32], a: &[f32]) {
    for (d, &h) in d.iter_mut().zip(a) {
        *d = if h > 0.0 { *d } else { 0.0 };
    }
}

/// Layers with at least this many outputs are computed two samples at a time
/// over each sample's non-zero inputs, vectorised across outputs; narrower ones
/// (the Q-value layer) over all inputs, many samples at a time (`narrow_in`).
pub const WIDE: usize = 8;

/// A narrow layer: `out[b][j] = bias[j] + sum_i x[b][i] * W[i][j]` in
/// ascending `i` (all terms). Layers of 4 outputs (the Q-values) hold the 4
/// outputs of `LANES / 4` samples in each vector on the AVX paths, 8 vectors at
/// a time ([`Simd::narrow_quads`]), and the samples left over (and every sample
/// on the portable path) one sample to a 4-lane vector, 8 samples at a time;
/// each output is one chain over `i` in order, so a batch row equals the
/// single-input result bit for bit.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub(crate) fn narrow_in<S: Simd>(
    s: S,
    x: &[f32],
    nin: usize,
    batch: usize,
    w: &[f32],
    bias: &[f32],
    out: &mut [f32],
) {
    let nout = bias.len();
    if nout != 4 {
        for b in 0..batch {
            let terms = (0..nin).map(|i| (i, x[b * nin + i]));
            let o = &mut out[b * nout..(b + 1) * nout];
            accumulate_in(s, o, Start::From(bias), terms, w, nout);
        }
        return;
    }
    let mut b0 = s.narrow_quads(x, nin, batch, w, bias, out);
    while b0 + 8 <= batch {
        narrow_group::<S, 8>(s, x, nin, w, bias, out, b0);
        b0 += 8;
    }
    while b0 < batch {
        narrow_group::<S, 1>(s, x, nin, w, bias, out, b0);
        b0 += 1;
    }
}

/// [`narrow`] for 4 outputs and the `G` samples from `b0` on.
#[inline(always)]
fn narrow_group<S: Simd, const G: usize>(
    s: S,
    x: &[f32],
    nin: usize,
    w: &[f32],
    bias: &[f32],
    out: &mut [f32],
    b0: usize,
) {
    let bv = s.load4(bias);
    let mut acc = [bv; G];
    let x = &x[b0 * nin..(b0 + G) * nin];
    let w = &w[..nin * 4];
    for i in 0..nin {
        // SAFETY: `i < nin` and `w` holds `nin * 4` values
        let wr = s.load4(unsafe { w.get_unchecked(i * 4..i * 4 + 4) });
        for (g, a) in acc.iter_mut().enumerate() {
            // SAFETY: `g < G` and `i < nin`, and `x` holds `G * nin` values
            // (the checked index cost a compare and a branch per term, a
            // third of the loop's instructions)
            let v = unsafe { *x.get_unchecked(g * nin + i) };
            *a = s.fma4(s.splat4(v), wr, *a);
        }
    }
    for (g, a) in acc.iter().enumerate() {
        s.store4(&mut out[(b0 + g) * 4..], *a);
    }
}

/// For every sample `s` of the batch: `out[s * ostride + off + k] += sum over j
/// of coef[s * cstride + j] * mat[j * mstride + k]` for `k < width`, over every
/// `j < cstride` in ascending order (zeros included). Four samples share each
/// pass over `mat`; each output gets the same operations in the same order
/// whatever the batch, so a batch row equals the single-sample result bit for bit.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub(crate) fn dense_rows_in<S: Simd>(
    s: S,
    out: &mut [f32],
    ostride: usize,
    off: usize,
    width: usize,
    coef: &[f32],
    cstride: usize,
    mat: &[f32],
    mstride: usize,
) {
    let batch = coef.len() / cstride;
    let mut s0 = 0;
    while s0 + 4 <= batch {
        dense_group::<S, 4>(s, out, ostride, off, width, coef, cstride, mat, mstride, s0);
        s0 += 4;
    }
    while s0 < batch {
        dense_group::<S, 1>(s, out, ostride, off, width, coef, cstride, mat, mstride, s0);
        s0 += 1;
    }
}

#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn dense_group<S: Simd, const G: usize>(
    s: S,
    out: &mut [f32],
    ostride: usize,
    off: usize,
    width: usize,
    coef: &[f32],
    cstride: usize,
    mat: &[f32],
    mstride: usize,
    s0: usize,
) {
    let l = S::LANES;
    let mut k0 = 0;
    while k0 + l <= width {
        dense_block::<S, G>(s, out, ostride, off, coef, cstride, mat, mstride, s0, k0);
        k0 += l;
    }
    while k0 < width {
        dense_block::<Scalar, G>(
            Scalar, out, ostride, off, coef, cstride, mat, mstride, s0, k0,
        );
        k0 += 1;
    }
}

/// One vector of outputs from `k0` on for the `G` samples from `s0` on.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn dense_block<S: Simd, const G: usize>(
    s: S,
    out: &mut [f32],
    ostride: usize,
    off: usize,
    coef: &[f32],
    cstride: usize,
    mat: &[f32],
    mstride: usize,
    s0: usize,
    k0: usize,
) {
    let at = |g: usize| (s0 + g) * ostride + off + k0;
    let mut acc = [s.splat(0.0); G];
    for (g, a) in acc.iter_mut().enumerate() {
        *a = s.load(&out[at(g)..]);
    }
    for j in 0..cstride {
        let row = s.load(&mat[j * mstride + k0..]);
        for (g, a) in acc.iter_mut().enumerate() {
            let c = s.splat(coef[(s0 + g) * cstride + j]);
            *a = s.fma(c, row, *a);
        }
    }
    for (g, a) in acc.iter().enumerate() {
        s.store(&mut out[at(g)..], *a);
    }
}

/// Which values of each row are non-zero (the terms a sum may skip), as bit
/// sets of 64 values a word, built with one vector compare per `LANES` values
/// and read in ascending order with the values taken from the rows themselves.
/// (Lists of indices and values, made by compressing each vector into them,
/// took most of the samples of a 65-64 layer's forward pass in a profile on a
/// Zen 5 EPYC, their stores at positions that hang on the previous count;
/// with the bit sets the learning step was about 3% faster, alternated runs.)
#[derive(Clone, Debug, Default)]
pub(crate) struct NonZeros {
    /// Values per row.
    n: usize,
    /// Words per row.
    words: usize,
    bits: Vec<u64>,
}

impl NonZeros {
    /// The bit sets of the `batch` rows of `n` values of `x` (NaN counts as
    /// non-zero), on the path of token `s`.
    #[inline(always)]
    pub(crate) fn build_in<S: Simd>(&mut self, s: S, x: &[f32], n: usize, batch: usize) {
        let words = n.div_ceil(64);
        (self.n, self.words) = (n, words);
        // every word is written below
        self.bits.resize(batch * words, 0);
        nonzeros_build_in(s, &mut self.bits[..batch * words], x, n, words);
    }

    /// The indices of row `s`'s non-zero values, ascending.
    #[inline(always)]
    pub(crate) fn row(&self, s: usize) -> impl Iterator<Item = usize> + Clone + '_ {
        BitTerms::new(&self.bits[s * self.words..(s + 1) * self.words])
    }

    /// The terms of row `s` of `x` (the rows [`NonZeros::build_in`] was given):
    /// its non-zero values with their indices, ascending.
    #[inline(always)]
    pub(crate) fn terms<'a>(&'a self, s: usize, x: &'a [f32]) -> Counted<'a> {
        let row = &x[s * self.n..(s + 1) * self.n];
        Counted::new(
            &self.bits[s * self.words..(s + 1) * self.words],
            self.n,
            row,
            1,
        )
    }
}

/// The set bits of a run of words, in ascending order.
#[derive(Clone)]
struct BitTerms<'a> {
    words: &'a [u64],
    /// The word at hand and its bits not yet read.
    w: usize,
    cur: u64,
}

impl<'a> BitTerms<'a> {
    #[inline(always)]
    fn new(words: &'a [u64]) -> BitTerms<'a> {
        let cur = words.first().copied().unwrap_or(0);
        BitTerms { words, w: 0, cur }
    }
}

impl Iterator for BitTerms<'_> {
    type Item = usize;
    #[inline(always)]
    fn next(&mut self) -> Option<usize> {
        while self.cur == 0 {
            self.w += 1;
            self.cur = *self.words.get(self.w)?;
        }
        let i = self.w * 64 + self.cur.trailing_zeros() as usize;
        self.cur &= self.cur - 1;
        Some(i)
    }
}

/// The terms of one row of a [`NonZeros`] or one column of a [`ByColumn`]:
/// the set bits `i` of its words in ascending order, each with the value
/// `vals[i * stride]`, and how many there are (so that
/// [`accumulate_pair_counted_in`] runs loops of known length, without a test
/// per term of which list has ended).
#[derive(Clone)]
pub(crate) struct Counted<'a> {
    bits: BitTerms<'a>,
    /// Terms not yet read.
    left: usize,
    /// Every term is below this.
    limit: usize,
    vals: &'a [f32],
    stride: usize,
}

impl<'a> Counted<'a> {
    /// The terms of `words`, whose set bits are all below `limit`, with values
    /// from `vals`. Panics unless `vals` holds `(limit - 1) * stride + 1` values.
    #[inline(always)]
    fn new(words: &'a [u64], limit: usize, vals: &'a [f32], stride: usize) -> Counted<'a> {
        assert!(limit == 0 || vals.len() > (limit - 1) * stride);
        debug_assert!(words.len() * 64 < limit + 64);
        let left = words.iter().map(|w| w.count_ones() as usize).sum();
        Counted {
            bits: BitTerms::new(words),
            left,
            limit,
            vals,
            stride,
        }
    }

    /// The next term; only while terms are left.
    #[inline(always)]
    fn next_known(&mut self) -> (usize, f32) {
        debug_assert!(self.left > 0);
        self.left -= 1;
        let b = &mut self.bits;
        while b.cur == 0 {
            b.w += 1;
            // SAFETY: a set bit is left, so a word after `w` holds it
            b.cur = unsafe { *b.words.get_unchecked(b.w) };
        }
        let i = b.w * 64 + b.cur.trailing_zeros() as usize;
        b.cur &= b.cur - 1;
        // SAFETY: every set bit is below `limit`, and `vals` holds the values
        // of every index below it (checked in `new`)
        (i, unsafe { *self.vals.get_unchecked(i * self.stride) })
    }
}

impl Iterator for Counted<'_> {
    type Item = (usize, f32);
    #[inline(always)]
    fn next(&mut self) -> Option<(usize, f32)> {
        (self.left > 0).then(|| self.next_known())
    }
}

/// The rows where each column of a [`NonZeros`] is non-zero, as bit sets of
/// 64 rows a word: the rows' bit sets transposed, and read in ascending row
/// order. (Listing them by a counting sort, with its scattered writes, took a
/// tenth of a learning step; an OR per non-zero entry, its loops ending at a
/// different place in every row, a third of a 65-64-4 backward pass on a Zen 5
/// EPYC.)
#[derive(Clone, Debug, Default)]
pub(crate) struct ByColumn {
    rows: usize,
    words: usize,
    bits: Vec<u64>,
}

impl ByColumn {
    /// The bit sets of the `cols` columns of the first `rows` rows of `src`.
    #[inline(always)]
    pub(crate) fn build(&mut self, src: &NonZeros, cols: usize, rows: usize) {
        let words = rows.div_ceil(64);
        (self.rows, self.words) = (rows, words);
        self.bits.clear();
        self.bits.resize(cols * words, 0);
        assert!(src.bits.len() >= rows * src.words && cols <= src.words * 64);
        // the bit matrix transposed, in blocks of 64 rows by 64 columns
        let mut block = [0u64; 64];
        for rb in 0..words {
            let r_end = (rows - rb * 64).min(64);
            for cw in 0..src.words {
                let kc = cols.saturating_sub(cw * 64).min(64);
                if kc <= FEW_COLUMNS {
                    // a few columns in this word (the 65th input of a 65-64
                    // layer): each gathered bit by bit, not the 64 x 64
                    // transpose for one column
                    for k in 0..kc {
                        let mut b = 0u64;
                        for r in 0..r_end {
                            b |= ((src.bits[(rb * 64 + r) * src.words + cw] >> k) & 1) << r;
                        }
                        self.bits[(cw * 64 + k) * words + rb] = b;
                    }
                    continue;
                }
                for (k, b) in block.iter_mut().enumerate() {
                    *b = if k < r_end {
                        src.bits[(rb * 64 + k) * src.words + cw]
                    } else {
                        0
                    };
                }
                transpose64(&mut block);
                for (k, &b) in block.iter().enumerate().take(cols.saturating_sub(cw * 64)) {
                    self.bits[(cw * 64 + k) * words + rb] = b;
                }
            }
        }
    }

    /// Column `c`'s terms: its rows `r` in ascending order, each with the value
    /// `x[r * stride + c]`, read from the bit sets as they are used.
    #[inline(always)]
    pub(crate) fn terms<'a>(&'a self, c: usize, x: &'a [f32], stride: usize) -> Counted<'a> {
        let words = &self.bits[c * self.words..(c + 1) * self.words];
        Counted::new(words, self.rows, &x[c..], stride)
    }
}

/// Up to this many columns in a word of a [`NonZeros`] row, [`ByColumn::build`]
/// gathers each column's bits directly instead of transposing 64 x 64 bits.
const FEW_COLUMNS: usize = 8;

/// Transposes a 64 x 64 bit matrix in place: afterwards bit `c` of word `r`
/// is what bit `r` of word `c` was. Six rounds of swapping blocks of half the
/// size the round before (Hacker's Delight, 7-3), without a branch on the data.
#[inline(always)]
fn transpose64(a: &mut [u64; 64]) {
    let mut j = 32;
    let mut m: u64 = 0x0000_0000_ffff_ffff;
    while j != 0 {
        let mut k = 0;
        while k < 64 {
            // swap the high `j` bits of word k with the low `j` bits of k + j
            let t = ((a[k] >> j) ^ a[k + j]) & m;
            a[k + j] ^= t;
            a[k] ^= t << j;
            k = (k + j + 1) & !j;
        }
        j >>= 1;
        m ^= m << j;
    }
}

/// The body of [`NonZeros::build_in`] (`words` per row, each written): each
/// word of 64 values assembled from `64 / LANES` vector compares in a register
/// and written once, then the last word from the rest, by vectors and then one
/// by one. (An OR into memory per vector, each waiting on the last one's
/// store, took a fifth of a 65-64-4 forward pass; one loop over the vectors
/// with a test for each word's end, 0.6-1.9% of a `best` learning step more
/// than these fixed blocks: in-process A/B runs, Zen 5 EPYC.)
#[inline(always)]
fn nonzeros_build_in<S: Simd>(s: S, bits: &mut [u64], x: &[f32], n: usize, words: usize) {
    let l = S::LANES;
    let full = n / 64;
    for (row, out) in x.chunks_exact(n).zip(bits.chunks_exact_mut(words)) {
        for (block, o) in row.chunks_exact(64).zip(out.iter_mut()) {
            let mut word = 0u64;
            for k in 0..64 / l {
                word |= (s.nonzero_bits(s.load(&block[k * l..])) as u64) << (k * l);
            }
            *o = word;
        }
        let tail = &row[full * 64..];
        if !tail.is_empty() {
            let (mut word, mut c) = (0u64, 0);
            while c + l <= tail.len() {
                word |= (s.nonzero_bits(s.load(&tail[c..])) as u64) << c;
                c += l;
            }
            for (k, &v) in tail[c..].iter().enumerate() {
                word |= ((v != 0.0) as u64) << (c + k);
            }
            out[full] = word;
        }
    }
}

/// One RMSProp update of every parameter (see [`crate::optim::RmsProp`] for the
/// rule and the flushing of tiny values). Element-wise. With `decay` `c`, the
/// gradient is `c * p + g` first (one fused multiply-add, as
/// [`axpy_in`] adds an L2 term to the gradients).
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub(crate) fn rmsprop(
    params: &mut [f32],
    grads: &[f32],
    v: &mut [f32],
    decay: Option<f32>,
    lr: f32,
    rho: f32,
    eps: f32,
    eps_inside: bool,
    tiny_grad: f32,
    tiny_param: f32,
) {
    let one_minus_rho = 1.0 - rho;
    for ((p, &g), v) in params.iter_mut().zip(grads).zip(v.iter_mut()) {
        let g = match decay {
            Some(c) => c.mul_add(*p, g),
            None => g,
        };
        let g = if g.abs() < tiny_grad { 0.0 } else { g };
        let nv = rho * *v + one_minus_rho * (g * g);
        *v = if nv < f32::MIN_POSITIVE { 0.0 } else { nv };
        let den = if eps_inside {
            (*v + eps).sqrt()
        } else {
            v.sqrt() + eps
        };
        let np = *p - lr * g / den;
        *p = if np.abs() < tiny_param { 0.0 } else { np };
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn transpose_swaps_rows_and_columns() {
        let check = |rows: usize, cols: usize| {
            let src: Vec<f32> = (0..rows * cols).map(|k| k as f32).collect();
            let mut out = vec![f32::NAN; rows * cols + 1];
            transpose(&src, rows, cols, &mut out);
            for r in 0..rows {
                for c in 0..cols {
                    assert_eq!(out[c * rows + r], src[r * cols + c], "{rows} x {cols}");
                }
            }
            assert!(
                out[rows * cols].is_nan(),
                "nothing past the matrix is written"
            );
        };
        for (rows, cols) in [
            (64, 4),
            (4, 64),
            (4, 4),
            (3, 5),
            (1, 7),
            (7, 1),
            (0, 4),
            (4, 0),
        ] {
            check(rows, cols);
        }
    }

    #[test]
    fn peak_fma_rows_sums_the_listed_rows_on_every_path() {
        let w = ROWS_WIDTH;
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let mat: Floats = (0..65 * w)
            .map(|_| rng.random_range(-1.0f32..1.0))
            .collect();
        let mut idx: Vec<u32> = (0..2 * 37).map(|_| rng.random_range(0..65)).collect();
        // the first and the last row are read
        (idx[5], idx[6]) = (0, 64);
        let vals: Vec<f32> = (0..2 * 37)
            .map(|_| rng.random_range(-2.0f32..2.0))
            .collect();
        // each output one chain over its sum's terms in order
        let mut want = vec![0.0f32; 2 * w];
        for (k, (&i, &c)) in idx.iter().zip(&vals).enumerate() {
            let o = &mut want[(k % 2) * w..][..w];
            for (j, o) in o.iter_mut().enumerate() {
                *o = c.mul_add(mat[i as usize * w + j], *o);
            }
        }
        let terms = RowTerms::new(65, idx, vals).unwrap();
        assert_eq!(terms.len(), 37);
        for path in KernelPath::supported() {
            let mut out = vec![f32::NAN; 2 * w];
            let flops = with_path(path, || peak_fma_rows(&mat, &terms, &mut out)).unwrap();
            assert_eq!(flops, 2 * 74 * w as u64);
            assert_eq!(out, want, "{path}");
        }
        // an index past the matrix, or terms that do not pair up, are refused
        let err = RowTerms::new(65, vec![0, 65], vec![1.0, 1.0]).unwrap_err();
        assert!(err.to_string().contains("index 65 is past"), "{err}");
        assert!(RowTerms::new(65, vec![0, 1, 2], vec![1.0; 3]).is_err());
        assert!(RowTerms::new(65, vec![0, 1], vec![1.0]).is_err());
        // a matrix without the terms' rows is refused before any is read
        let short = std::panic::catch_unwind(|| {
            peak_fma_rows(&mat[..64 * w], &terms, &mut [0.0; 2 * ROWS_WIDTH])
        });
        assert!(short.is_err());
    }

    #[test]
    fn floats_stay_64_byte_aligned_and_resize_like_a_vec() {
        let aligned = |f: &Floats| f.is_empty() || (f.as_ptr() as usize).is_multiple_of(64);
        let mut f = Floats::default();
        let mut v: Vec<f32> = Vec::new();
        // growth past several reallocations, shrinking, regrowing with
        // another value, clearing: the same values as a Vec, always aligned
        for (n, x) in [
            (1, 1.0),
            (63, 2.0),
            (64, 3.0),
            (65, 4.0),
            (300, 5.0),
            (7, 6.0),
            (1000, -0.0),
            (0, 7.0),
            (129, 8.0),
        ] {
            f.resize(n, x);
            v.resize(n, x);
            assert_eq!(&f[..], &v[..], "resize to {n}");
            assert!(aligned(&f), "resize to {n}");
        }
        f.clear();
        assert!(f.is_empty());
        f.extend_from_slice(&[1.0, 2.0]);
        assert_eq!(&f[..], &[1.0, 2.0]);
        assert!(aligned(&f));
        let z = Floats::zeros(33);
        assert!(aligned(&z) && z.len() == 33 && z.iter().all(|&x| x.to_bits() == 0));
        let c = Floats::from(vec![0.5f32; 17]).clone();
        assert!(aligned(&c) && c[..] == [0.5; 17][..]);
        let it: Floats = (0..20).map(|i| i as f32).collect();
        assert!(aligned(&it) && it[19] == 19.0);
    }

    #[test]
    fn names_round_trip_and_the_portable_path_is_always_supported() {
        for p in KernelPath::ALL {
            assert_eq!(KernelPath::from_name(p.name()), Some(p));
        }
        assert_eq!(KernelPath::from_name("sse9"), None);
        assert_eq!(KernelPath::supported().last(), Some(&KernelPath::Portable));
        assert!(KernelPath::detect().is_supported());
    }

    #[test]
    fn with_path_forces_and_restores_the_thread_path() {
        let before = active_path();
        let inside = with_path(KernelPath::Portable, active_path).unwrap();
        assert_eq!(inside, KernelPath::Portable);
        assert_eq!(active_path(), before);
        for p in KernelPath::ALL.into_iter().filter(|p| !p.is_supported()) {
            let e = with_path(p, || ()).unwrap_err().to_string();
            assert!(e.contains("not supported"), "{e}");
        }
    }

    /// Sums of many terms whose rounding differs between a fused and an unfused
    /// multiply-add, so that a path that did not fuse, or reordered, would differ.
    fn awkward(n: usize, seed: u32) -> Vec<f32> {
        let mut s = seed.wrapping_mul(2654435761).wrapping_add(1);
        (0..n)
            .map(|_| {
                s ^= s << 13;
                s ^= s >> 17;
                s ^= s << 5;
                (s as f32 / u32::MAX as f32 - 0.5) * 3.1
            })
            .collect()
    }

    #[test]
    fn accumulate_is_a_fused_chain_in_term_order_on_every_path() {
        let (terms_n, width) = (37, 64 + 16 + 8 + 4 + 3);
        let mat = awkward(terms_n * width, 1);
        let coef = awkward(terms_n, 2);
        let bias = awkward(width, 3);
        // the scalar definition, term by term
        let want: Vec<f32> = (0..width)
            .map(|k| {
                let mut a = bias[k];
                for t in 0..terms_n {
                    a = coef[t].mul_add(mat[t * width + k], a);
                }
                a
            })
            .collect();
        let unfused: Vec<f32> = (0..width)
            .map(|k| {
                let mut a = bias[k];
                for t in 0..terms_n {
                    a += coef[t] * mat[t * width + k];
                }
                a
            })
            .collect();
        assert_ne!(want, unfused, "the data must tell fused from unfused sums");
        for p in KernelPath::supported() {
            let got = with_path(p, || {
                with_simd!(|s| {
                    let mut out = vec![0.0; width];
                    let terms = coef.iter().copied().enumerate();
                    accumulate_in(s, &mut out, Start::From(&bias), terms, &mat, width);
                    out
                })
            })
            .unwrap();
            assert_eq!(got, want, "path {p}");
        }
    }

    #[test]
    fn narrow_layers_are_fused_chains_in_input_order_on_every_path() {
        // every batch size around the quad groups (4 and 2 samples a vector,
        // 8 vectors a group) and input counts with and without a remainder
        // of the blocks of four
        for nin in [4, 5, 7, 37, 64, 65] {
            for batch in [1, 3, 4, 5, 8, 15, 16, 17, 31, 32, 33, 40, 64, 71] {
                let x = awkward(batch * nin, (nin * 100 + batch) as u32);
                let w = awkward(nin * 4, nin as u32);
                let bias = awkward(4, 9);
                let mut want = vec![0.0f32; batch * 4];
                for b in 0..batch {
                    for j in 0..4 {
                        let mut acc = bias[j];
                        for i in 0..nin {
                            acc = x[b * nin + i].mul_add(w[i * 4 + j], acc);
                        }
                        want[b * 4 + j] = acc;
                    }
                }
                for p in KernelPath::supported() {
                    let mut out = vec![f32::NAN; batch * 4];
                    with_path(p, || {
                        with_simd!(|s| narrow_in(s, &x, nin, batch, &w, &bias, &mut out))
                    })
                    .unwrap();
                    let b = |v: &[f32]| v.iter().map(|f| f.to_bits()).collect::<Vec<_>>();
                    assert_eq!(b(&out), b(&want), "path {p}, nin {nin}, batch {batch}");
                }
            }
        }
    }

    #[test]
    fn accumulate_pair_equals_two_accumulates_bit_for_bit() {
        // two rows of bit sets over 70 columns (two words), the first with 7
        // terms, the second with 12; widths with and without a rest after
        // the blocks of four vectors
        for width in [64, 16, 80, 19] {
            let cols = 70;
            let mat = awkward(cols * width, 4);
            let bias = awkward(width, 5);
            let vals = awkward(2 * cols, 6);
            let mut x = vec![0.0f32; 2 * cols];
            for m in 0..7 {
                x[m * 10 + 3] = vals[m];
            }
            for m in 0..12 {
                x[cols + m * 5 + 9] = vals[cols + m];
            }
            for p in KernelPath::supported() {
                with_path(p, || {
                    let mut nz = NonZeros::default();
                    with_simd!(|s| nz.build_in(s, &x, cols, 2));
                    assert_eq!((nz.terms(0, &x).count(), nz.terms(1, &x).count()), (7, 12));
                    let start = Start::From(&bias);
                    // with either list the longer one
                    let (mut c, mut d) = (vec![0.0; width], vec![0.0; width]);
                    let (mut e, mut f) = (vec![0.0; width], vec![0.0; width]);
                    with_simd!(|s| {
                        let (x0, x1) = (nz.terms(0, &x), nz.terms(1, &x));
                        accumulate_pair_counted_in(s, &mut c, &mut d, start, x0, x1, &mat, width);
                        let (x0, x1) = (nz.terms(0, &x), nz.terms(1, &x));
                        accumulate_pair_counted_in(s, &mut f, &mut e, start, x1, x0, &mat, width);
                    });
                    assert_eq!((&e, &f), (&c, &d), "swapped, path {p}, width {width}");
                    for (out, r) in [(&c, 0), (&d, 1)] {
                        let mut want = vec![0.0; width];
                        let row = &x[r * cols..(r + 1) * cols];
                        let terms = row.iter().enumerate().filter(|t| *t.1 != 0.0);
                        let terms = terms.map(|(i, &v)| (i, v));
                        with_simd!(|s| accumulate_in(
                            s,
                            &mut want,
                            Start::From(&bias),
                            terms,
                            &mat,
                            width
                        ));
                        assert_eq!(out, &want, "path {p}, width {width}");
                    }
                })
                .unwrap();
            }
        }
    }

    #[test]
    fn non_zeros_are_the_same_on_every_path_for_any_row_length() {
        for n in [1, 7, 16, 17, 33, 64, 65, 114, 128, 130, 200] {
            let mut x = awkward(3 * n, n as u32);
            for (i, v) in x.iter_mut().enumerate() {
                if i % 3 != 1 {
                    *v = if i % 7 == 0 { -0.0 } else { 0.0 };
                }
            }
            x[n / 2] = f32::NAN;
            let want: Vec<Vec<(usize, u32)>> = x
                .chunks(n)
                .map(|row| {
                    let nz = row.iter().enumerate().filter(|(_, v)| **v != 0.0);
                    nz.map(|(i, v)| (i, v.to_bits())).collect()
                })
                .collect();
            for p in KernelPath::supported() {
                // built before on other rows, all non-zero: nothing of them stays
                let mut nz = NonZeros::default();
                let ones = vec![1.0; 4 * 131];
                with_path(p, || with_simd!(|s| nz.build_in(s, &ones, 131, 4))).unwrap();
                with_path(p, || with_simd!(|s| nz.build_in(s, &x, n, 3))).unwrap();
                for (r, w) in want.iter().enumerate() {
                    let got: Vec<(usize, u32)> =
                        nz.terms(r, &x).map(|(i, v)| (i, v.to_bits())).collect();
                    assert_eq!(&got, w, "path {p}, n {n}, row {r}");
                    let idx: Vec<usize> = w.iter().map(|t| t.0).collect();
                    assert_eq!(nz.row(r).collect::<Vec<_>>(), idx);
                }
            }
        }
    }

    #[test]
    fn non_zeros_list_the_nonzero_entries_of_each_row_in_order() {
        let x = [0.0, 1.5, 0.0, -2.0, 0.0, 0.0, 3.0, 0.0];
        let mut nz = NonZeros::default();
        nz.build_in(Scalar, &x, 4, 2);
        assert_eq!(nz.row(0).collect::<Vec<_>>(), [1, 3]);
        assert_eq!(nz.row(1).collect::<Vec<_>>(), [2]);
        assert_eq!(nz.terms(0, &x).collect::<Vec<_>>(), [(1, 1.5), (3, -2.0)]);
        let mut by_col = ByColumn::default();
        by_col.build(&nz, 4, 2);
        let column = |c: usize| -> (Vec<usize>, Vec<f32>) { by_col.terms(c, &x, 4).unzip() };
        assert_eq!(column(0), (vec![], vec![]));
        assert_eq!(column(1), (vec![0], vec![1.5]));
        assert_eq!(column(2), (vec![1], vec![3.0]));
        assert_eq!(column(3), (vec![0], vec![-2.0]));
    }

    #[test]
    fn transpose64_moves_bit_c_of_word_r_to_bit_r_of_word_c() {
        let mut x = 0x2545f491u64;
        let a: [u64; 64] = std::array::from_fn(|_| {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            x
        });
        let mut t = a;
        transpose64(&mut t);
        for (r, &row) in a.iter().enumerate() {
            for (c, &col) in t.iter().enumerate() {
                assert_eq!((col >> r) & 1, (row >> c) & 1, "row {r}, column {c}");
            }
        }
    }

    #[test]
    fn by_column_of_many_columns_and_rows_is_the_transpose() {
        // 70 rows (two words of rows) of 130 columns (three words of columns,
        // the last with 2: gathered, not transposed), and the word ends
        // around FEW_COLUMNS (64 + 8 gathered, 64 + 9 transposed), each built
        // after a larger matrix so that nothing of it may stay
        for (rows, cols) in [(70, 130), (32, 65), (33, 72), (31, 73), (64, 64), (1, 3)] {
            let x: Vec<f32> = (0..rows * cols)
                .map(|k| if (k * 7919) % 5 < 2 { k as f32 } else { 0.0 })
                .collect();
            let mut by_col = ByColumn::default();
            let ones = vec![1.0; 100 * 140];
            let mut nz = NonZeros::default();
            nz.build_in(Scalar, &ones, 140, 100);
            by_col.build(&nz, 140, 100);
            nz.build_in(Scalar, &x, cols, rows);
            by_col.build(&nz, cols, rows);
            for c in 0..cols {
                let got: Vec<(usize, f32)> = by_col.terms(c, &x, cols).collect();
                let want: Vec<(usize, f32)> = (0..rows)
                    .filter(|&r| x[r * cols + c] != 0.0)
                    .map(|r| (r, x[r * cols + c]))
                    .collect();
                assert_eq!(got, want, "{rows} x {cols}: column {c}");
            }
        }
    }

    #[test]
    fn by_column_lists_rows_in_ascending_order_across_words() {
        // 150 rows of 3 columns: column 0 non-zero on rows divisible by 7,
        // column 2 on every row from 60 on (across the 64-row word bound)
        let rows = 150;
        let mut x = vec![0.0f32; rows * 3];
        for r in 0..rows {
            if r % 7 == 0 {
                x[r * 3] = r as f32 + 1.0;
            }
            if r >= 60 {
                x[r * 3 + 2] = -(r as f32);
            }
        }
        let mut nz = NonZeros::default();
        nz.build_in(Scalar, &x, 3, rows);
        let mut by_col = ByColumn::default();
        by_col.build(&nz, 3, rows);
        for c in 0..3 {
            let (idx, vals): (Vec<usize>, Vec<f32>) = by_col.terms(c, &x, 3).unzip();
            let want: Vec<usize> = (0..rows).filter(|&r| x[r * 3 + c] != 0.0).collect();
            assert_eq!(idx, want, "column {c}");
            let want_vals: Vec<f32> = want.iter().map(|&r| x[r * 3 + c]).collect();
            assert_eq!(vals, want_vals, "column {c}");
        }
    }
}
