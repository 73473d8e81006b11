//! The statistics of the study's tables: mean and sample standard deviation, Student-t
//! confidence intervals, and Welch's t-test between two sets of runs.

use statrs::distribution::{ContinuousCDF, StudentsT};

pub fn mean(values: &[f64]) -> f64 {
    if values.is_empty() { f64::NAN } else { values.iter().sum::<f64>() / values.len() as f64 }
}

/// The sample standard deviation (n − 1); 0 for a single value, NaN for none.
pub fn std(values: &[f64]) -> f64 {
    match values.len() {
        0 => f64::NAN,
        1 => 0.0,
        n => {
            let m = mean(values);
            (values.iter().map(|v| (v - m).powi(2)).sum::<f64>() / (n - 1) as f64).sqrt()
        }
    }
}

/// The two-sided 95% quantile of Student's t with `df` degrees of freedom.
pub fn t95(df: f64) -> f64 {
    StudentsT::new(0.0, 1.0, df).map_or(f64::NAN, |t| t.inverse_cdf(0.975))
}

/// Mean and the half-width of its 95% Student-t confidence interval (n − 1 degrees of freedom).
pub fn mean_ci95(values: &[f64]) -> (f64, f64) {
    let n = values.len() as f64;
    if values.len() < 2 {
        return (mean(values), f64::NAN);
    }
    (mean(values), t95(n - 1.0) * std(values) / n.sqrt())
}

/// Welch's comparison of the means of `a` and `b`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Welch {
    /// mean(a) − mean(b).
    pub difference: f64,
    pub ci_low: f64,
    pub ci_high: f64,
    /// Two-sided p-value.
    pub p: f64,
    pub df: f64,
}

/// `None` when either side has fewer than two values.
pub fn welch(a: &[f64], b: &[f64]) -> Option<Welch> {
    if a.len() < 2 || b.len() < 2 {
        return None;
    }
    let (na, nb) = (a.len() as f64, b.len() as f64);
    let (va, vb) = (std(a).powi(2) / na, std(b).powi(2) / nb);
    let difference = mean(a) - mean(b);
    let se = (va + vb).sqrt();
    if se == 0.0 {
        let p = if difference == 0.0 { 1.0 } else { 0.0 };
        return Some(Welch {
            difference,
            ci_low: difference,
            ci_high: difference,
            p,
            df: na + nb - 2.0,
        });
    }
    let df = (va + vb).powi(2) / (va.powi(2) / (na - 1.0) + vb.powi(2) / (nb - 1.0));
    let t = StudentsT::new(0.0, 1.0, df).ok()?;
    let half = t.inverse_cdf(0.975) * se;
    let p = 2.0 * (1.0 - t.cdf((difference / se).abs()));
    Some(Welch { difference, ci_low: difference - half, ci_high: difference + half, p, df })
}

/// The two-sided p of a difference between two proportions `(hits, n)`, by the pooled z test;
/// 1 where both are 0 % or both 100 %.
pub fn two_proportions((a, na): (usize, usize), (b, nb): (usize, usize)) -> f64 {
    let (na, nb) = (na.max(1) as f64, nb.max(1) as f64);
    let pooled = (a + b) as f64 / (na + nb);
    let se = (pooled * (1.0 - pooled) * (1.0 / na + 1.0 / nb)).sqrt();
    if se == 0.0 {
        return 1.0;
    }
    let z = (a as f64 / na - b as f64 / nb) / se;
    let normal = statrs::distribution::Normal::new(0.0, 1.0).expect("the standard normal");
    2.0 * (1.0 - statrs::distribution::ContinuousCDF::cdf(&normal, z.abs()))
}

/// The median of the values that are there; NaN when none are.
pub fn median(values: impl IntoIterator<Item = f64>) -> f64 {
    let mut v: Vec<f64> = values.into_iter().filter(|x| x.is_finite()).collect();
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 { v[n / 2] } else { (v[n / 2 - 1] + v[n / 2]) / 2.0 }
}
