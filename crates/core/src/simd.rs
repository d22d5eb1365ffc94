//! A guard against a slowdown that faer 0.24's hand-written x86 matrix kernels cause.

/// Clears the "dirty upper vector state" that faer 0.24's hand-written x86 matrix kernels
/// (the `private-gemm-x86` assembly) leave behind: they return without `vzeroupper`, and on
/// Intel cores every later legacy-SSE instruction on that thread then pays a merge penalty.
/// Plain scalar loops (kernel evaluations, the normal generator) were measured running about
/// 20x slower on a thread after one sequential faer product. Running any compiler-generated
/// AVX function fixes it, because LLVM ends such functions with `vzeroupper`; this runs a
/// tiny one through faer's own (safe) SIMD dispatcher. Call it after every faer routine that
/// may use those kernels, on the thread that ran it.
#[inline]
pub fn clear_upper_simd_state() {
    use faer::traits::pulp::{Arch, Simd, WithSimd};
    // The vector store keeps LLVM from scalarising the function; a function that writes a
    // vector register is the kind that LLVM ends with `vzeroupper`.
    struct Touch<'a>(&'a mut [f64]);
    impl WithSimd for Touch<'_> {
        type Output = ();
        #[inline(always)]
        fn with_simd<S: Simd>(self, simd: S) {
            let (head, _) = S::as_mut_simd_f64s(self.0);
            for v in head {
                *v = simd.add_f64s(*v, *v);
            }
        }
    }
    let mut buf = std::hint::black_box([1.0f64; 16]);
    Arch::new().dispatch(Touch(&mut buf));
    std::hint::black_box(&buf);
}
