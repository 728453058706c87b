//! The loops over particles ([`crate::simd::dispatched`]: built for the baseline and for AVX2).
//!
//! Each loop's slices are separate arguments, so the compiler knows the ones written do not
//! overlap the ones read, and vectorises without run-time checks.
// `&` and `|` between tests keep the loops free of jumps, so that they vectorise.
#![allow(clippy::needless_bitwise_bool)]

use crate::simd::dispatched;

use super::MIN_NORM_M;

/// What [`steer_kernel`] needs besides the lanes.
#[derive(Debug, Clone, Copy)]
pub(super) struct SteerConstants {
    pub(super) ee_m: (f64, f64, f64),
    pub(super) gain_per_s: f64,
    pub(super) max_speed_m_per_s: f64,
    /// The share of the way the average moves toward this tick's action.
    pub(super) step: f64,
    /// The input's direction, linear and angular parts (zero when not scoring), and the
    /// length scale at which rotations count.
    pub(super) unit: (f64, f64, f64),
    pub(super) angular_unit: (f64, f64, f64),
    pub(super) angular_scale_m: f64,
}

dispatched! {
/// `Lanes::steer`'s loop. For every particle: `steer_through` toward its target, as fast as the
/// distance left allows (zero when not finite: NaN and ±∞ survive into the sum of squares);
/// its average (held in place, the action's linear part counts as zero); and when `SCORE`, the
/// alignment of the input's direction with the action — taken from the way to the target, as
/// the speed limit scales the action and leaves its direction — and, for [`evidence_kernel`],
/// the input's direction dotted with the average and the average's squared size, whose angular
/// part counts when `ANGULAR` (the linear-and-angular sub-space). `inputs` is the
/// target (x, y, z), `beyond_m`, the squared tolerance and the averages before (linear x, y, z,
/// angular x, y, z). Without `TURNING` every angular average is zero, before and after, and
/// those lanes are neither read nor written. Returns how many actions were not finite.
fn steer_kernel<const SCORE: bool, const ANGULAR: bool, const TURNING: bool>(
    k: &SteerConstants,
    inputs: [&[f64]; 11],
    ax: &mut [f64],
    ay: &mut [f64],
    az: &mut [f64],
    d2s: &mut [f64],
    cos: &mut [f64],
    mx: &mut [f64],
    my: &mut [f64],
    mz: &mut [f64],
    wx: &mut [f64],
    wy: &mut [f64],
    wz: &mut [f64],
    dots: &mut [f64],
    m2s: &mut [f64],
) -> u64 {
    let [tx, ty, tz, beyond, tol2, px, py, pz, qx, qy, qz] = inputs;
    let n = tx.len();
    let (ty, tz, beyond, tol2) = (&ty[..n], &tz[..n], &beyond[..n], &tol2[..n]);
    let (px, py, pz, qx, qy, qz) = (&px[..n], &py[..n], &pz[..n], &qx[..n], &qy[..n], &qz[..n]);
    let (ax, ay, az, d2s, cos) = (&mut ax[..n], &mut ay[..n], &mut az[..n], &mut d2s[..n], &mut cos[..n]);
    let (mx, my, mz) = (&mut mx[..n], &mut my[..n], &mut mz[..n]);
    let (wx, wy, wz, dots, m2s) = (&mut wx[..n], &mut wy[..n], &mut wz[..n], &mut dots[..n], &mut m2s[..n]);
    let (ex, ey, ez) = k.ee_m;
    let (ux, uy, uz) = k.unit;
    let (vx, vy, vz) = k.angular_unit;
    let s = k.angular_scale_m;
    let step = k.step;
    let keep = 1.0 - step;
    let restart = step >= 1.0;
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
        let finite = (lx * lx + ly * ly + lz * lz).is_finite();
        broken += u64::from(!finite);
        let (lx, ly, lz) = if finite { (lx, ly, lz) } else { (0.0, 0.0, 0.0) };
        (ax[i], ay[i], az[i]) = (lx, ly, lz);
        d2s[i] = d2;
        // Held in place, the action's linear part is no direction to judge the human by.
        let (ox, oy, oz) = if d2 <= tol2[i] { (0.0, 0.0, 0.0) } else { (lx, ly, lz) };
        let p = (px[i], py[i], pz[i]);
        let q = if TURNING { (qx[i], qy[i], qz[i]) } else { (0.0, 0.0, 0.0) };
        // An average that has nothing yet starts at the first sample, as the window does.
        let empty = (p.0 == 0.0) & (p.1 == 0.0) & (p.2 == 0.0);
        let fresh = restart | (empty & (q.0 == 0.0) & (q.1 == 0.0) & (q.2 == 0.0));
        let m = if fresh {
            (ox, oy, oz)
        } else {
            (p.0 * keep + ox * step, p.1 * keep + oy * step, p.2 * keep + oz * step)
        };
        let w = if fresh { (0.0, 0.0, 0.0) } else { (q.0 * keep, q.1 * keep, q.2 * keep) };
        (mx[i], my[i], mz[i]) = m;
        if TURNING {
            (wx[i], wy[i], wz[i]) = w;
        }
        if SCORE {
            let c = (ux * dx + uy * dy + uz * dz) / dist;
            let live = finite & !at_target & (speed >= MIN_NORM_M);
            cos[i] = if live { c.clamp(-1.0, 1.0) } else { f64::NAN };
            let mut dot = ux * m.0 + uy * m.1 + uz * m.2;
            let mut m2 = m.0 * m.0 + m.1 * m.1 + m.2 * m.2;
            if ANGULAR {
                let (sx, sy, sz) = (w.0 * s, w.1 * s, w.2 * s);
                dot += vx * sx + vy * sy + vz * sz;
                m2 += sx * sx + sy * sy + sz * sz;
            }
            (dots[i], m2s[i]) = (dot, m2);
        }
    }
    broken
}
}

dispatched! {
/// The end of `Lanes::steer`'s loop, on its own so that the square roots and divisions of
/// separate particles overlap: the alignment of the input's direction with each average, from
/// [`steer_kernel`]'s dot products and squared sizes (NaN: undefined).
fn evidence_kernel(dots: &[f64], m2s: &[f64], evidence_cos: &mut [f64]) {
    let n = dots.len();
    let (m2s, evidence_cos) = (&m2s[..n], &mut evidence_cos[..n]);
    for i in 0..n {
        let (dot, m2) = (dots[i], m2s[i]);
        let defined = m2.is_finite() & dot.is_finite() & (m2 >= MIN_NORM_M * MIN_NORM_M);
        evidence_cos[i] = if defined {
            (dot / m2.sqrt()).clamp(-1.0, 1.0)
        } else {
            f64::NAN
        };
    }
}
}

dispatched! {
/// `Lanes::advance_marks`' loop. `lanes` is the target (x, y, z), the way from the waypoint
/// before (x, y, z), the next waypoint (x, y, z), the squared distance to the target, the squared
/// tolerance and the squared gap to the next waypoint; `flags` is `may_advance` and `slow`.
fn marks_kernel(
    ee_m: nalgebra::Vector3<f64>,
    lanes: [&[f64]; 12],
    flags: [&[bool]; 2],
    holds: &mut [bool],
    recompute: &mut [bool],
) {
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
