//! The paper's analysis: means with standard errors, a one-way repeated-measures ANOVA over
//! conditions (participants as subjects), and Bonferroni-corrected paired t-tests between
//! conditions. Distributions from `statrs`.

use serde::{Deserialize, Serialize};
use statrs::distribution::{ContinuousCDF, FisherSnedecor, StudentsT};

/// Mean and standard error of the mean (sample standard deviation over √n; 0 for one value).
/// `None` for no values.
pub fn mean_se(values: &[f64]) -> Option<(f64, f64)> {
    let n = values.len();
    if n == 0 {
        return None;
    }
    let mean = values.iter().sum::<f64>() / n as f64;
    if n == 1 {
        return Some((mean, 0.0));
    }
    let var = values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1) as f64;
    Some((mean, (var / n as f64).sqrt()))
}

/// The median (the mean of the middle two for an even count); `None` for no values or any
/// NaN.
pub fn median(values: &[f64]) -> Option<f64> {
    if values.is_empty() || values.iter().any(|v| v.is_nan()) {
        return None;
    }
    let mut sorted = values.to_vec();
    sorted.sort_by(f64::total_cmp);
    let n = sorted.len();
    Some(if n % 2 == 1 {
        sorted[n / 2]
    } else {
        f64::midpoint(sorted[n / 2 - 1], sorted[n / 2])
    })
}

/// A repeated-measures ANOVA's result.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Anova {
    /// The F statistic (infinite when the error term vanishes and the conditions differ).
    pub f: f64,
    /// Degrees of freedom of the conditions (k − 1).
    pub df_conditions: f64,
    /// Degrees of freedom of the error ((k − 1)(n − 1)).
    pub df_error: f64,
    /// The p-value.
    pub p: f64,
}

/// One-way repeated-measures ANOVA: `data[subject][condition]`, every subject with a value
/// under every condition. `None` with fewer than two subjects or two conditions.
pub fn rm_anova(data: &[Vec<f64>]) -> Option<Anova> {
    let n = data.len();
    let k = data.first()?.len();
    if n < 2 || k < 2 || data.iter().any(|row| row.len() != k) {
        return None;
    }
    let all = (n * k) as f64;
    let grand = data.iter().flatten().sum::<f64>() / all;
    let ss_total: f64 = data.iter().flatten().map(|v| (v - grand).powi(2)).sum();
    let ss_subjects: f64 = data
        .iter()
        .map(|row| k as f64 * (row.iter().sum::<f64>() / k as f64 - grand).powi(2))
        .sum();
    let ss_conditions: f64 = (0..k)
        .map(|j| {
            let mean = data.iter().map(|row| row[j]).sum::<f64>() / n as f64;
            n as f64 * (mean - grand).powi(2)
        })
        .sum();
    let ss_error = (ss_total - ss_subjects - ss_conditions).max(0.0);
    let df_conditions = (k - 1) as f64;
    let df_error = ((k - 1) * (n - 1)) as f64;
    let ms_conditions = ss_conditions / df_conditions;
    let ms_error = ss_error / df_error;
    // Rounding leaves a residue of order 1e-12 of the total where there is no error at all.
    let negligible = 1e-12 * ss_total.max(f64::MIN_POSITIVE);
    let (f, p) = if ss_error <= negligible {
        if ss_conditions <= negligible {
            (0.0, 1.0)
        } else {
            (f64::INFINITY, 0.0)
        }
    } else {
        let f = ms_conditions / ms_error;
        let dist = FisherSnedecor::new(df_conditions, df_error).ok()?;
        (f, dist.sf(f))
    };
    Some(Anova {
        f,
        df_conditions,
        df_error,
        p,
    })
}

/// A paired t-test's result.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PairedT {
    /// Mean of the differences a − b.
    pub mean_difference: f64,
    /// The t statistic (infinite when every difference is the same non-zero number).
    pub t: f64,
    /// Degrees of freedom (n − 1).
    pub df: f64,
    /// Two-sided p-value, uncorrected.
    pub p: f64,
}

/// Two-sided paired t-test of `a` against `b` (the same subjects in the same order). `None`
/// with fewer than two pairs.
pub fn paired_t(a: &[f64], b: &[f64]) -> Option<PairedT> {
    if a.len() != b.len() || a.len() < 2 {
        return None;
    }
    let d: Vec<f64> = a.iter().zip(b).map(|(x, y)| x - y).collect();
    let (mean, se) = mean_se(&d)?;
    let df = (d.len() - 1) as f64;
    let scale = mean.abs().max(1.0);
    let (t, p) = if se <= 1e-12 * scale {
        if mean.abs() <= 1e-12 * scale {
            (0.0, 1.0)
        } else {
            (f64::INFINITY.copysign(mean), 0.0)
        }
    } else {
        let t = mean / se;
        let dist = StudentsT::new(0.0, 1.0, df).ok()?;
        (t, 2.0 * dist.sf(t.abs()))
    };
    Some(PairedT {
        mean_difference: mean,
        t,
        df,
        p,
    })
}

/// Bonferroni's correction of `p` for `comparisons` tests.
pub fn bonferroni(p: f64, comparisons: usize) -> f64 {
    (p * comparisons.max(1) as f64).min(1.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mean_and_standard_error() {
        let (m, se) = mean_se(&[2.0, 4.0, 4.0, 4.0, 5.0, 5.0, 7.0, 9.0]).unwrap();
        assert_eq!(m, 5.0);
        // Sample sd = sqrt(32/7).
        assert!((se - (32.0_f64 / 7.0).sqrt() / 8f64.sqrt()).abs() < 1e-12);
        assert_eq!(mean_se(&[3.0]), Some((3.0, 0.0)));
        assert_eq!(mean_se(&[]), None);
    }

    #[test]
    fn median_of_odd_and_even_counts_and_of_nothing() {
        assert_eq!(median(&[3.0, 1.0, 2.0]), Some(2.0));
        assert_eq!(median(&[4.0, 1.0, 3.0, 2.0]), Some(2.5));
        assert_eq!(median(&[]), None);
        assert_eq!(median(&[1.0, f64::NAN]), None);
    }

    #[test]
    fn anova_matches_a_worked_example() {
        // Four subjects, three conditions. By hand: grand mean 5, SS_total = 28,
        // SS_subjects = 12, SS_conditions = 14, SS_error = 2: F(2, 6) = (14/2)/(2/6) = 21.
        let data = vec![
            vec![3.0, 5.0, 4.0],
            vec![4.0, 7.0, 7.0],
            vec![2.0, 5.0, 5.0],
            vec![5.0, 7.0, 6.0],
        ];
        let a = rm_anova(&data).unwrap();
        assert!((a.f - 21.0).abs() < 1e-9, "{a:?}");
        assert_eq!((a.df_conditions, a.df_error), (2.0, 6.0));
        // For 2 and 6 degrees of freedom P(F > f) = (1 + 2f/6)^(−3): 8^(−3) = 1/512.
        assert!((a.p - 1.0 / 512.0).abs() < 1e-9, "{a:?}");
        let same = vec![vec![1.0, 1.0], vec![2.0, 2.0]];
        assert_eq!(rm_anova(&same).unwrap().p, 1.0);
        let shifted = vec![vec![1.0, 2.0], vec![3.0, 4.0]];
        assert_eq!(rm_anova(&shifted).unwrap().p, 0.0);
        assert!(rm_anova(&[vec![1.0, 2.0]]).is_none());
    }

    #[test]
    fn paired_t_matches_a_worked_example() {
        // Differences 1, 2, 3: mean 2, sd 1, se 1/√3, t = 2√3 ≈ 3.4641 on 2 df; the two-sided
        // p is 1 − t/√(t² + 2) for 2 df.
        let t = paired_t(&[2.0, 4.0, 6.0], &[1.0, 2.0, 3.0]).unwrap();
        let want_t = 2.0 * 3f64.sqrt();
        assert!((t.t - want_t).abs() < 1e-12);
        let want_p = 1.0 - want_t / (want_t * want_t + 2.0).sqrt();
        assert!((t.p - want_p).abs() < 1e-9, "{t:?}");
        assert_eq!(paired_t(&[1.0, 2.0], &[1.0, 2.0]).unwrap().p, 1.0);
        assert_eq!(paired_t(&[2.0, 3.0], &[1.0, 2.0]).unwrap().p, 0.0);
        assert_eq!(bonferroni(0.02, 10), 0.2);
        assert_eq!(bonferroni(0.3, 10), 1.0);
    }
}
