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

use std::cell::Cell;
use std::sync::atomic::{AtomicU8, Ordering};

/// An instruction set the kernels can run on.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum KernelPath {
    /// x86-64 with AVX-512F (16 lanes of f32), AVX2 and FMA.
    Avx512,
    /// x86-64 with AVX2 and FMA (8 lanes).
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
                std::arch::is_x86_feature_detected!("avx512f")
                    && std::arch::is_x86_feature_detected!("avx2")
                    && std::arch::is_x86_feature_detected!("fma")
            }
            #[cfg(target_arch = "x86_64")]
            KernelPath::Avx2Fma => {
                std::arch::is_x86_feature_detected!("avx2")
                    && std::arch::is_x86_feature_detected!("fma")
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

/// Runs `f` with the AVX-512 token, compiled for AVX-512F + AVX2 + FMA.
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
#[target_feature(enable = "avx512f,avx2,fma")]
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
#[target_feature(enable = "avx2,fma")]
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
    /// Writes the lanes of `v` whose bit is set in `bits`, in lane order, to
    /// the start of `vals`, and their lane numbers plus `base` to the start of
    /// `idx` (both `LANES` long; the values after the first
    /// `bits.count_ones()` may be overwritten).
    #[inline(always)]
    fn compress(self, v: Self::V, bits: u32, base: u32, idx: &mut [u32], vals: &mut [f32]) {
        let mut lanes = [0.0f32; 16];
        self.store(&mut lanes, v);
        let mut m = bits;
        let mut k = 0;
        while m != 0 {
            let i = m.trailing_zeros();
            idx[k] = base + i;
            vals[k] = lanes[i as usize];
            k += 1;
            m &= m - 1;
        }
    }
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
    use super::Simd;
    use std::arch::x86_64::*;

    /// AVX-512F: 16 lanes. Made only on a machine with AVX-512F, AVX2 and FMA.
    #[derive(Clone, Copy)]
    pub(crate) struct Avx512(());

    /// AVX2 + FMA: 8 lanes. Made only on a machine with AVX2 and FMA.
    #[derive(Clone, Copy)]
    pub(crate) struct Avx2(());

    impl Avx512 {
        /// SAFETY: the caller has checked that the machine has AVX-512F, AVX2, FMA.
        #[inline(always)]
        pub(crate) unsafe fn new() -> Avx512 {
            Avx512(())
        }
    }

    impl Avx2 {
        /// SAFETY: the caller has checked that the machine has AVX2 and FMA.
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
        fn compress(self, v: __m512, bits: u32, base: u32, idx: &mut [u32], vals: &mut [f32]) {
            let (idx, vals) = (&mut idx[..16], &mut vals[..16]);
            // compressed in registers and stored whole: a compressing store
            // to memory is microcoded on Intel cores, about five times slower
            // SAFETY: AVX-512F runs (as for `splat`); both slices hold 16 values
            unsafe {
                let iota = _mm512_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15);
                let at = _mm512_add_epi32(iota, _mm512_set1_epi32(base as i32));
                let m = bits as u16;
                _mm512_storeu_ps(vals.as_mut_ptr(), _mm512_maskz_compress_ps(m, v));
                _mm512_storeu_si512(idx.as_mut_ptr().cast(), _mm512_maskz_compress_epi32(m, at));
            }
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
/// over terms0 of c * mat[t]` and the same for `out1`, each in its own order
/// (as two [`accumulate_in`] calls, bit for bit), with both in flight together.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub(crate) fn accumulate_pair_in<S: Simd>(
    s: S,
    out0: &mut [f32],
    out1: &mut [f32],
    start: Start,
    idx0: &[u32],
    vals0: &[f32],
    idx1: &[u32],
    vals1: &[f32],
    mat: &[f32],
    stride: usize,
) {
    let (n, l) = (out0.len(), S::LANES);
    assert_eq!(n, out1.len());
    let terms = [(idx0, vals0), (idx1, vals1)];
    let mut j = 0;
    while j + 4 * l <= n {
        let (a0, a1) = block_pair::<S, 4>(s, [out0, out1], start, terms, mat, stride, j);
        for r in 0..4 {
            s.store(&mut out0[j + r * l..], a0[r]);
            s.store(&mut out1[j + r * l..], a1[r]);
        }
        j += 4 * l;
    }
    for (o, (idx, vals)) in [out0, out1].into_iter().zip(terms) {
        let rest = idx.iter().zip(vals).map(|(&i, &c)| (i as usize, c));
        let mut k = j;
        while k + l <= n {
            block::<S, 1, _>(s, o, start, rest.clone(), mat, stride, k);
            k += l;
        }
        while k < n {
            block::<Scalar, 1, _>(Scalar, o, start, rest.clone(), mat, stride, k);
            k += 1;
        }
    }
}

/// The terms of one sample: indices and values.
type Terms<'a> = (&'a [u32], &'a [f32]);

#[inline(always)]
fn block_pair<S: Simd, const R: usize>(
    s: S,
    out: [&[f32]; 2],
    start: Start,
    terms: [Terms; 2],
    mat: &[f32],
    stride: usize,
    j: usize,
) -> ([S::V; R], [S::V; R]) {
    let l = S::LANES;
    let (mut a0, mut a1) = ([s.splat(0.0); R], [s.splat(0.0); R]);
    for r in 0..R {
        a0[r] = start.vec(s, out[0], j + r * l);
        a1[r] = start.vec(s, out[1], j + r * l);
    }
    #[inline(always)]
    fn row(mat: &[f32], t: u32, stride: usize, j: usize, len: usize) -> &[f32] {
        let at = t as usize * stride + j;
        &mat[at..at + len]
    }
    let [(i0, v0), (i1, v1)] = terms;
    let common = i0.len().min(i1.len());
    for m in 0..common {
        let (r0, r1) = (
            row(mat, i0[m], stride, j, R * l),
            row(mat, i1[m], stride, j, R * l),
        );
        let (c0, c1) = (s.splat(v0[m]), s.splat(v1[m]));
        for r in 0..R {
            a0[r] = s.fma(c0, s.load(&r0[r * l..]), a0[r]);
            a1[r] = s.fma(c1, s.load(&r1[r * l..]), a1[r]);
        }
    }
    for (a, (idx, vals)) in [(&mut a0, (i0, v0)), (&mut a1, (i1, v1))] {
        for (&ti, &c) in idx[common..].iter().zip(&vals[common..]) {
            let (rw, c) = (row(mat, ti, stride, j, R * l), s.splat(c));
            for r in 0..R {
                a[r] = s.fma(c, s.load(&rw[r * l..]), a[r]);
            }
        }
    }
    (a0, a1)
}

/// [`accumulate_pair_in`] over two iterators of terms `(t, c)`: `out0 = start
/// + sum over terms0 of c * mat[t]` and the same for `out1`, each in its own
/// order, with both in flight together (bit for bit two [`accumulate_in`]
/// calls). For terms made on the fly, such as a column's rows read from bit
/// sets ([`ByColumn::terms`]), without writing them to lists first.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub(crate) fn accumulate_pair_iter_in<S: Simd, I0, I1>(
    s: S,
    out0: &mut [f32],
    out1: &mut [f32],
    start: Start,
    terms0: I0,
    terms1: I1,
    mat: &[f32],
    stride: usize,
) where
    I0: Iterator<Item = (usize, f32)> + Clone,
    I1: Iterator<Item = (usize, f32)> + Clone,
{
    let (n, l) = (out0.len(), S::LANES);
    assert_eq!(n, out1.len());
    let mut j = 0;
    while j + 4 * l <= n {
        let (mut a0, mut a1) = ([s.splat(0.0); 4], [s.splat(0.0); 4]);
        for r in 0..4 {
            a0[r] = start.vec(s, out0, j + r * l);
            a1[r] = start.vec(s, out1, j + r * l);
        }
        let (mut t0, mut t1) = (terms0.clone(), terms1.clone());
        // (a function, not a closure: a closure does not inherit the target
        // features of the function it is made in, and its vector intrinsics
        // became calls, 3x slower)
        #[inline(always)]
        fn add<S: Simd>(s: S, a: &mut [S::V; 4], (t, c): (usize, f32), mat: &[f32], at: usize) {
            let l = S::LANES;
            let (row, c) = (&mat[t * at..][..4 * l], s.splat(c));
            for (r, a) in a.iter_mut().enumerate() {
                *a = s.fma(c, s.load(&row[r * l..]), *a);
            }
        }
        let m = &mat[j..];
        loop {
            match (t0.next(), t1.next()) {
                (Some(x0), Some(x1)) => {
                    add(s, &mut a0, x0, m, stride);
                    add(s, &mut a1, x1, m, stride);
                }
                (Some(x0), None) => {
                    add(s, &mut a0, x0, m, stride);
                    for x in t0.by_ref() {
                        add(s, &mut a0, x, m, stride);
                    }
                    break;
                }
                (None, Some(x1)) => {
                    add(s, &mut a1, x1, m, stride);
                    for x in t1.by_ref() {
                        add(s, &mut a1, x, m, stride);
                    }
                    break;
                }
                (None, None) => break,
            }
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
#[target_feature(enable = "avx512f,avx2,fma")]
unsafe fn peak_fma_avx512(iterations: u64, one: f32, step: f32, out: &mut (f64, u64)) {
    // SAFETY: compiled for and called only on AVX-512F + AVX2 + FMA
    peak_fma_in(unsafe { x86::Avx512::new() }, iterations, one, step, out)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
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
    for r in 0..rows {
        for c in 0..cols {
            out[c * rows + r] = src[r * cols + c];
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
/// (the Q-value layer) over all inputs, eight samples at a time.
pub const WIDE: usize = 8;

/// A narrow layer: `out[b][j] = bias[j] + sum_i x[b][i] * W[i][j]` in
/// ascending `i` (all terms). Layers of 4 outputs (the Q-values) hold one
/// sample's outputs in a 4-lane vector and run 8 samples at a time; each
/// output is one chain over `i` in order, so a batch row equals the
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
    let mut b0 = 0;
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

/// Per-row lists of the indices of non-zero values (the terms a sum may skip),
/// with the values, built without branches.
#[derive(Clone, Debug, Default)]
pub(crate) struct NonZeros {
    idx: Vec<u32>,
    vals: Vec<f32>,
    start: Vec<usize>,
}

impl NonZeros {
    /// The lists of the `batch` rows of `n` values of `x` (NaN counts as
    /// non-zero), on the path of token `s`.
    #[inline(always)]
    pub(crate) fn build_in<S: Simd>(&mut self, s: S, x: &[f32], n: usize, batch: usize) {
        self.fit(n, batch);
        nonzeros_build_in(s, self, x, n, batch);
    }

    #[inline(always)]
    fn fit(&mut self, n: usize, batch: usize) {
        self.idx.resize(batch * n, 0);
        self.vals.resize(batch * n, 0.0);
        self.start.clear();
        self.start.push(0);
    }

    /// The indices of row `s`, ascending.
    #[inline(always)]
    pub(crate) fn row(&self, s: usize) -> &[u32] {
        &self.idx[self.start[s]..self.start[s + 1]]
    }

    /// The indices and values of row `s` (after [`NonZeros::build_in`]).
    #[inline(always)]
    pub(crate) fn terms(&self, s: usize) -> (&[u32], &[f32]) {
        let r = self.start[s]..self.start[s + 1];
        (&self.idx[r.clone()], &self.vals[r])
    }
}

/// The rows where each column of a [`NonZeros`] is non-zero, as bit sets of
/// 64 rows a word: built with one OR per listed entry and read in ascending
/// row order. (Listing them by a counting sort instead, with its scattered
/// writes, took a tenth of a learning step.)
#[derive(Clone, Debug, Default)]
pub(crate) struct ByColumn {
    words: usize,
    bits: Vec<u64>,
}

impl ByColumn {
    /// The bit sets of the `cols` columns of the first `rows` rows of `src`.
    #[inline(always)]
    pub(crate) fn build(&mut self, src: &NonZeros, cols: usize, rows: usize) {
        self.words = rows.div_ceil(64);
        self.bits.clear();
        self.bits.resize(cols * self.words, 0);
        for r in 0..rows {
            let (w, bit) = (r / 64, 1u64 << (r % 64));
            for &c in src.row(r) {
                self.bits[c as usize * self.words + w] |= bit;
            }
        }
    }

    /// Column `c`'s terms: its rows `r` in ascending order, each with the value
    /// `x[r * stride + c]`, read from the bit sets as they are used.
    #[inline(always)]
    pub(crate) fn terms<'a>(
        &'a self,
        c: usize,
        x: &'a [f32],
        stride: usize,
    ) -> impl Iterator<Item = (usize, f32)> + Clone + 'a {
        ColumnTerms {
            words: &self.bits[c * self.words..(c + 1) * self.words],
            w: 0,
            cur: self.bits.get(c * self.words).copied().unwrap_or(0),
            x,
            stride,
            c,
        }
    }
}

/// The terms of one column of a [`ByColumn`] ([`ByColumn::terms`]).
#[derive(Clone)]
struct ColumnTerms<'a> {
    words: &'a [u64],
    /// The word at hand and its bits not yet read.
    w: usize,
    cur: u64,
    x: &'a [f32],
    stride: usize,
    c: usize,
}

impl Iterator for ColumnTerms<'_> {
    type Item = (usize, f32);
    #[inline(always)]
    fn next(&mut self) -> Option<(usize, f32)> {
        while self.cur == 0 {
            self.w += 1;
            self.cur = *self.words.get(self.w)?;
        }
        let r = self.w * 64 + self.cur.trailing_zeros() as usize;
        self.cur &= self.cur - 1;
        Some((r, self.x[r * self.stride + self.c]))
    }
}

/// The body of [`NonZeros::build_in`] (buffers sized, `start` holding the
/// first 0): one vector compare per `LANES` values, then the set bits in
/// ascending order.
#[inline(always)]
fn nonzeros_build_in<S: Simd>(s: S, nz: &mut NonZeros, x: &[f32], n: usize, batch: usize) {
    let l = S::LANES;
    let mut k = 0;
    let (idx, vals) = (&mut nz.idx[..batch * n], &mut nz.vals[..batch * n]);
    for row in x[..batch * n].chunks_exact(n) {
        let mut c = 0;
        while c + l <= n {
            let v = s.load(&row[c..]);
            let bits = s.nonzero_bits(v);
            let m = bits.count_ones() as usize;
            // `k <= row start + c` and `c + l <= n`: the `l` values fit
            s.compress(v, bits, c as u32, &mut idx[k..k + l], &mut vals[k..k + l]);
            k += m;
            c += l;
        }
        // the rest without a branch: every value is written at `k` and kept
        // only if non-zero (`k` never passes this value's own position, so the
        // write is in bounds); a branch here was mispredicted on about every
        // row of the 4 Q-values' gradients (one non-zero among them)
        for (i, &v) in row.iter().enumerate().skip(c) {
            idx[k] = i as u32;
            vals[k] = v;
            k += (v != 0.0) as usize;
        }
        nz.start.push(k);
    }
}

/// One RMSProp update of every parameter (see [`crate::optim::RmsProp`] for the
/// rule and the flushing of tiny values). Element-wise.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub(crate) fn rmsprop(
    params: &mut [f32],
    grads: &[f32],
    v: &mut [f32],
    lr: f32,
    rho: f32,
    eps: f32,
    eps_inside: bool,
    tiny_grad: f32,
    tiny_param: f32,
) {
    let one_minus_rho = 1.0 - rho;
    for ((p, &g), v) in params.iter_mut().zip(grads).zip(v.iter_mut()) {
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
    fn accumulate_pair_equals_two_accumulates_bit_for_bit() {
        for width in [64, 16, 80, 19] {
            let rows = 20;
            let mat = awkward(rows * width, 4);
            let bias = awkward(width, 5);
            let vals = awkward(12, 6);
            let t0: Vec<(u32, f32)> = (0..7).map(|m| ((m * 3) as u32, vals[m])).collect();
            let t1: Vec<(u32, f32)> = (0..12).map(|m| (m as u32, vals[11 - m])).collect();
            for p in KernelPath::supported() {
                with_path(p, || {
                    let (mut a, mut b) = (vec![0.0; width], vec![0.0; width]);
                    let split =
                        |t: &[(u32, f32)]| -> (Vec<u32>, Vec<f32>) { t.iter().copied().unzip() };
                    let ((i0, v0), (i1, v1)) = (split(&t0), split(&t1));
                    let start = Start::From(&bias);
                    with_simd!(|s| accumulate_pair_in(
                        s, &mut a, &mut b, start, &i0, &v0, &i1, &v1, &mat, width
                    ));
                    // the iterator form, with either list the longer one
                    let (mut c, mut d) = (vec![0.0; width], vec![0.0; width]);
                    let (mut e, mut f) = (vec![0.0; width], vec![0.0; width]);
                    let it = |t: &[(u32, f32)]| {
                        t.iter().map(|&(i, c)| (i as usize, c)).collect::<Vec<_>>()
                    };
                    let (u0, u1) = (it(&t0), it(&t1));
                    with_simd!(|s| {
                        let (x0, x1) = (u0.iter().copied(), u1.iter().copied());
                        accumulate_pair_iter_in(s, &mut c, &mut d, start, x0, x1, &mat, width);
                        let (x0, x1) = (u0.iter().copied(), u1.iter().copied());
                        accumulate_pair_iter_in(s, &mut f, &mut e, start, x1, x0, &mat, width);
                    });
                    assert_eq!((&c, &d), (&a, &b), "iterator form, path {p}, width {width}");
                    assert_eq!((&e, &f), (&a, &b), "iterator form swapped, path {p}");
                    for (out, t) in [(&a, &t0), (&b, &t1)] {
                        let mut want = vec![0.0; width];
                        let terms = t.iter().map(|&(i, c)| (i as usize, c));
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
        for n in [1, 7, 16, 17, 33, 65] {
            let mut x = awkward(3 * n, n as u32);
            for (i, v) in x.iter_mut().enumerate() {
                if i % 3 != 1 {
                    *v = if i % 7 == 0 { -0.0 } else { 0.0 };
                }
            }
            x[n / 2] = f32::NAN;
            let want: Vec<Vec<(u32, u32)>> = x
                .chunks(n)
                .map(|row| {
                    let nz = row.iter().enumerate().filter(|(_, v)| **v != 0.0);
                    nz.map(|(i, v)| (i as u32, v.to_bits())).collect()
                })
                .collect();
            for p in KernelPath::supported() {
                let mut nz = NonZeros::default();
                with_path(p, || with_simd!(|s| nz.build_in(s, &x, n, 3))).unwrap();
                for (r, w) in want.iter().enumerate() {
                    let (idx, vals) = nz.terms(r);
                    let got: Vec<(u32, u32)> = idx
                        .iter()
                        .zip(vals)
                        .map(|(&i, v)| (i, v.to_bits()))
                        .collect();
                    assert_eq!(&got, w, "path {p}, n {n}, row {r}");
                    assert_eq!(nz.row(r), idx);
                }
            }
        }
    }

    #[test]
    fn non_zeros_list_the_nonzero_entries_of_each_row_in_order() {
        let x = [0.0, 1.5, 0.0, -2.0, 0.0, 0.0, 3.0, 0.0];
        let mut nz = NonZeros::default();
        nz.build_in(Scalar, &x, 4, 2);
        assert_eq!(nz.row(0), &[1, 3]);
        assert_eq!(nz.row(1), &[2]);
        assert_eq!(nz.terms(0), (&[1u32, 3][..], &[1.5f32, -2.0][..]));
        let mut by_col = ByColumn::default();
        by_col.build(&nz, 4, 2);
        let column = |c: usize| -> (Vec<usize>, Vec<f32>) { by_col.terms(c, &x, 4).unzip() };
        assert_eq!(column(0), (vec![], vec![]));
        assert_eq!(column(1), (vec![0], vec![1.5]));
        assert_eq!(column(2), (vec![1], vec![3.0]));
        assert_eq!(column(3), (vec![0], vec![-2.0]));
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
