//! Elementwise loops compiled for the widest vector unit the CPU has, chosen at run time.
//!
//! The default x86-64 target only allows 4-wide SSE; [`wide_fn!`] compiles a loop (written
//! once, `#[inline(always)]`) three times, for AVX-512F, AVX2 and the default target, and picks
//! one per call. The arithmetic is the same IEEE operations in the same order on every path
//! (Rust does not contract a·b + c into an FMA), so the result is too: the callers' tests
//! compare the dispatched path with the portable one bit for bit.

/// `$vis fn $name(args)` running `$portable(args)` compiled for AVX-512F or AVX2 when the CPU
/// has them.
macro_rules! wide_fn {
    ($(#[$m:meta])* $vis:vis fn $name:ident($($arg:ident: $ty:ty),* $(,)?) => $portable:ident) => {
        $(#[$m])*
        $vis fn $name($($arg: $ty),*) {
            #[cfg(target_arch = "x86_64")]
            {
                #[target_feature(enable = "avx512f")]
                unsafe fn avx512($($arg: $ty),*) {
                    $portable($($arg),*)
                }
                #[target_feature(enable = "avx2")]
                unsafe fn avx2($($arg: $ty),*) {
                    $portable($($arg),*)
                }
                if std::arch::is_x86_feature_detected!("avx512f") {
                    // SAFETY: AVX-512F was just detected.
                    return unsafe { avx512($($arg),*) };
                }
                if std::arch::is_x86_feature_detected!("avx2") {
                    // SAFETY: AVX2 was just detected.
                    return unsafe { avx2($($arg),*) };
                }
            }
            $portable($($arg),*)
        }
    };
}
pub(crate) use wide_fn;
