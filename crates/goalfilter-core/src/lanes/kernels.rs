//! The loops over particles, each compiled twice — for the baseline x86-64 and for AVX2 — and
//! chosen at run time by what the CPU has, so a build for any x86-64 machine runs 4 lanes wide
//! on one that has AVX2. Both give the same numbers to the bit: AVX2 adds width, no fused
//! multiply-add, and nothing here is reassociated.
//!
//! Each loop's slices are separate arguments, so the compiler knows the ones written do not
//! overlap the ones read, and vectorises without run-time checks.
#![allow(unsafe_code)]
// Calling the AVX2 build of a loop once the CPU is known to have AVX2.
// `&` and `|` between tests keep the loops free of jumps, so that they vectorise.
#![allow(clippy::needless_bitwise_bool)]

/// Defines `$name`, which runs `$body` built for AVX2 when the CPU has it, else for the
/// baseline.
macro_rules! dispatched {
    (
        $(#[$meta:meta])*
        fn $name:ident<$(const $c:ident: bool),*>($($arg:ident: $ty:ty),* $(,)?) -> $ret:ty $body:block
    ) => {
        $(#[$meta])*
        #[allow(clippy::too_many_arguments)] // One slice per lane: what lets the loop vectorise.
        #[inline(never)]
        pub(super) fn $name<$(const $c: bool),*>($($arg: $ty),*) -> $ret {
            #[cfg(target_arch = "x86_64")]
            if std::arch::is_x86_feature_detected!("avx2") {
                // SAFETY: the CPU has AVX2, just detected: all the AVX2 build asks of it.
                return unsafe { $name::avx2::<$($c),*>($($arg),*) };
            }
            $name::body::<$($c),*>($($arg),*)
        }

        mod $name {
            #[allow(clippy::wildcard_imports, unused_imports)] // The body is written in the parent module.
            use super::*;

            #[allow(clippy::too_many_arguments, clippy::inline_always)] // Inlined into each build.
            #[inline(always)]
            pub(super) fn body<$(const $c: bool),*>($($arg: $ty),*) -> $ret $body

            #[cfg(target_arch = "x86_64")]
            #[allow(clippy::too_many_arguments)]
            #[target_feature(enable = "avx2")]
            pub(super) fn avx2<$(const $c: bool),*>($($arg: $ty),*) -> $ret {
                body::<$($c),*>($($arg),*)
            }
        }
    };
}

use super::MIN_NORM_M;

/// What [`action_kernel`] needs besides the lanes.
#[derive(Debug, Clone, Copy)]
pub(super) struct ActionConstants {
    pub(super) ee_m: (f64, f64, f64),
    pub(super) gain_per_s: f64,
    pub(super) max_speed_m_per_s: f64,
    /// The input's direction (zero when not scoring).
    pub(super) unit: (f64, f64, f64),
}

dispatched! {
/// `Lanes::actions`' loop, over slices a function's arguments keep apart (so the compiler
/// knows they do not overlap and vectorises it). `targets` is x, y, z and `beyond_m`. Returns how
/// many actions' sums of squares are not finite.
fn action_kernel<const SCORE: bool>(
    k: &ActionConstants,
    targets: [&[f64]; 4],
    ax: &mut [f64],
    ay: &mut [f64],
    az: &mut [f64],
    d2s: &mut [f64],
    sizes: &mut [f64],
    cos: &mut [f64],
) -> u64 {
    let [tx, ty, tz, beyond] = targets;
    let n = tx.len();
    let (ty, tz, beyond) = (&ty[..n], &tz[..n], &beyond[..n]);
    let (ax, ay, az) = (&mut ax[..n], &mut ay[..n], &mut az[..n]);
    let (d2s, sizes, cos) = (&mut d2s[..n], &mut sizes[..n], &mut cos[..n]);
    let (ex, ey, ez) = k.ee_m;
    let (ux, uy, uz) = k.unit;
    let mut broken = 0_u64;
    for i in 0..n {
        let (dx, dy, dz) = (tx[i] - ex, ty[i] - ey, tz[i] - ez);
        let d2 = dx * dx + dy * dy + dz * dz;
        let dist = d2.sqrt();
        let speed = (k.gain_per_s * (dist + beyond[i])).min(k.max_speed_m_per_s);
        let at_target = dist <= MIN_NORM_M;
        let scale = speed / dist;
        let (lx, ly, lz) = if at_target {
            (0.0, 0.0, 0.0)
        } else {
            (dx * scale, dy * scale, dz * scale)
        };
        let size = lx * lx + ly * ly + lz * lz;
        (ax[i], ay[i], az[i]) = (lx, ly, lz);
        d2s[i] = d2;
        sizes[i] = size;
        // Not finite: NaN or ∞.
        broken += u64::from(!size.is_finite());
        if SCORE {
            let c = (ux * dx + uy * dy + uz * dz) / dist;
            let live = !at_target & (speed >= MIN_NORM_M);
            cos[i] = if live { c.clamp(-1.0, 1.0) } else { f64::NAN };
        }
    }
    broken
}
}

/// What [`average_kernel`] needs besides the lanes.
#[derive(Debug, Clone, Copy)]
pub(super) struct AverageConstants {
    pub(super) step: f64,
    pub(super) unit: (f64, f64, f64),
    pub(super) angular_unit: (f64, f64, f64),
    pub(super) angular_scale_m: f64,
}

dispatched! {
/// `Lanes::average`'s loop, over slices kept apart as [`action_kernel`]'s are. `inputs` is
/// `a_R` (x, y, z), the squared distance to the target and the squared tolerance, and the
/// averages before (linear x, y, z, angular x, y, z).
fn average_kernel<const SCORE: bool, const ANGULAR: bool>(
    k: &AverageConstants,
    inputs: [&[f64]; 11],
    mx: &mut [f64],
    my: &mut [f64],
    mz: &mut [f64],
    wx: &mut [f64],
    wy: &mut [f64],
    wz: &mut [f64],
    evidence_cos: &mut [f64],
) -> () {
    let [ax, ay, az, d2s, tol2, px, py, pz, qx, qy, qz] = inputs;
    let n = ax.len();
    let (ay, az, d2s, tol2) = (&ay[..n], &az[..n], &d2s[..n], &tol2[..n]);
    let (px, py, pz, qx, qy, qz) = (&px[..n], &py[..n], &pz[..n], &qx[..n], &qy[..n], &qz[..n]);
    let (mx, my, mz) = (&mut mx[..n], &mut my[..n], &mut mz[..n]);
    let (wx, wy, wz, evidence_cos) = (
        &mut wx[..n],
        &mut wy[..n],
        &mut wz[..n],
        &mut evidence_cos[..n],
    );
    let step = k.step;
    let keep = 1.0 - step;
    let restart = step >= 1.0;
    let (ux, uy, uz) = k.unit;
    let (vx, vy, vz) = k.angular_unit;
    let s = k.angular_scale_m;
    for i in 0..n {
        // Held in place, the action's linear part is no direction to judge the human by.
        let (ox, oy, oz) = if d2s[i] <= tol2[i] {
            (0.0, 0.0, 0.0)
        } else {
            (ax[i], ay[i], az[i])
        };
        let (p, q) = ((px[i], py[i], pz[i]), (qx[i], qy[i], qz[i]));
        // An average that has nothing yet starts at the first sample, as the window does.
        let empty = (p.0 == 0.0) & (p.1 == 0.0) & (p.2 == 0.0);
        let fresh = restart | (empty & (q.0 == 0.0) & (q.1 == 0.0) & (q.2 == 0.0));
        let m = if fresh {
            (ox, oy, oz)
        } else {
            (
                p.0 * keep + ox * step,
                p.1 * keep + oy * step,
                p.2 * keep + oz * step,
            )
        };
        let w = if fresh {
            (0.0, 0.0, 0.0)
        } else {
            (q.0 * keep, q.1 * keep, q.2 * keep)
        };
        (mx[i], my[i], mz[i]) = m;
        (wx[i], wy[i], wz[i]) = w;
        if SCORE {
            let mut dot = ux * m.0 + uy * m.1 + uz * m.2;
            let mut m2 = m.0 * m.0 + m.1 * m.1 + m.2 * m.2;
            if ANGULAR {
                let (sx, sy, sz) = (w.0 * s, w.1 * s, w.2 * s);
                dot += vx * sx + vy * sy + vz * sz;
                m2 += sx * sx + sy * sy + sz * sz;
            }
            let defined =
                (m2 <= f64::MAX) & (dot.abs() <= f64::MAX) & (m2 >= MIN_NORM_M * MIN_NORM_M);
            evidence_cos[i] = if defined {
                (dot / m2.sqrt()).clamp(-1.0, 1.0)
            } else {
                f64::NAN
            };
        }
    }
}
}

dispatched! {
/// `Lanes::advance_marks`' loop. `lanes` is the target (x, y, z), the way from the waypoint
/// before (x, y, z), the next waypoint (x, y, z), the squared distance to the target, the squared
/// tolerance and the squared gap to the next waypoint; `flags` is `may_advance` and `slow`.
/// (`_UNUSED` only gives the loop the dispatcher's shape.)
fn marks_kernel<const _UNUSED: bool>(
    ee_m: nalgebra::Vector3<f64>,
    lanes: [&[f64]; 12],
    flags: [&[bool]; 2],
    holds: &mut [bool],
    recompute: &mut [bool],
) -> () {
    let [tx, ty, tz, bx, by, bz, nx, ny, nz, d2s, tol2, gap2] = lanes;
    let [may_advance, slow] = flags;
    let n = tx.len();
    let (ty, tz, bx, by, bz) = (&ty[..n], &tz[..n], &bx[..n], &by[..n], &bz[..n]);
    let (nx, ny, nz, d2s, tol2, gap2) = (&nx[..n], &ny[..n], &nz[..n], &d2s[..n], &tol2[..n], &gap2[..n]);
    let (may_advance, slow) = (&may_advance[..n], &slow[..n]);
    let (holds, recompute) = (&mut holds[..n], &mut recompute[..n]);
    let (ex, ey, ez) = (ee_m.x, ee_m.y, ee_m.z);
    for i in 0..n {
        let position_ok = d2s[i] <= tol2[i];
        let (dx, dy, dz) = (ex - tx[i], ey - ty[i], ez - tz[i]);
        let ahead = dx * bx[i] + dy * by[i] + dz * bz[i] >= 0.0;
        let (fx, fy, fz) = (nx[i] - ex, ny[i] - ey, nz[i] - ez);
        let nearer = fx * fx + fy * fy + fz * fz < gap2[i];
        let passed = !position_ok & ahead & nearer;
        recompute[i] = slow[i] | (may_advance[i] & (position_ok | passed));
        holds[i] = position_ok;
    }
}
}
