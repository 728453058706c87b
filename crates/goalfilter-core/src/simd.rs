//! Loops built twice — for the baseline x86-64 and for AVX2 — and chosen at run time by what
//! the CPU has, so that a build for any x86-64 machine runs four `f64` lanes wide on one that
//! has AVX2. Both builds give the same numbers to the bit: AVX2 adds width, not fused
//! multiply-add (Rust never contracts `a * b + c`), and nothing is reassociated. On other
//! architectures only the baseline build exists.

/// Defines `$name`, which runs `$body` built for AVX2 when the CPU has it, else for the
/// baseline.
macro_rules! dispatched {
    (
        $(#[$meta:meta])*
        fn $name:ident $(<$(const $c:ident: bool),*>)? ($($arg:ident: $ty:ty),* $(,)?) $(-> $ret:ty)? $body:block
    ) => {
        $(#[$meta])*
        #[allow(clippy::too_many_arguments)] // One slice per lane: what lets the loop vectorise.
        #[inline(never)]
        #[allow(unsafe_code)] // Calling the AVX2 build once the CPU is known to have AVX2.
        pub(super) fn $name $(<$(const $c: bool),*>)? ($($arg: $ty),*) $(-> $ret)? {
            #[cfg(target_arch = "x86_64")]
            if std::arch::is_x86_feature_detected!("avx2") {
                // SAFETY: the CPU has AVX2, just detected: all the AVX2 build asks of it.
                return unsafe { $name::avx2 $(::<$($c),*>)? ($($arg),*) };
            }
            $name::body $(::<$($c),*>)? ($($arg),*)
        }

        mod $name {
            #[allow(clippy::wildcard_imports, unused_imports)] // The body is written in the parent module.
            use super::*;

            #[allow(clippy::too_many_arguments, clippy::inline_always)] // Inlined into each build.
            #[inline(always)]
            pub(super) fn body $(<$(const $c: bool),*>)? ($($arg: $ty),*) $(-> $ret)? $body

            #[cfg(target_arch = "x86_64")]
            #[allow(clippy::too_many_arguments)]
            #[target_feature(enable = "avx2")]
            pub(super) fn avx2 $(<$(const $c: bool),*>)? ($($arg: $ty),*) $(-> $ret)? {
                body $(::<$($c),*>)? ($($arg),*)
            }
        }
    };
}

pub(crate) use dispatched;
