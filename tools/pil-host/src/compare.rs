//! Bit-for-bit comparison of two per-period traces.

use dsa_sim::sim::trace::Column;
use dsa_sim::Trace;

/// Result of comparing every field of every period.
#[derive(Clone, Debug, Default)]
pub struct Comparison {
    /// Periods compared.
    pub periods: usize,
    /// Values (period × field) that differ in their bits.
    pub mismatches: usize,
    /// The first difference: (field, period, reference, candidate).
    pub first: Option<(&'static str, usize, f64, f64)>,
    /// Largest |reference − candidate| per field (NaN pairs count as equal when both are
    /// NaN with the same bits, as a differing bit pattern counts as a mismatch).
    pub max_abs: Vec<(&'static str, f64)>,
}

impl Comparison {
    /// Whether the traces were identical.
    pub fn identical(&self) -> bool {
        self.mismatches == 0
    }

    /// Largest difference over all fields.
    pub fn max_abs_overall(&self) -> f64 {
        self.max_abs.iter().map(|(_, d)| *d).fold(0.0, f64::max)
    }
}

/// Compares `candidate` with `reference` field by field, bit for bit.
pub fn compare(reference: &Trace, candidate: &Trace) -> Comparison {
    compare_columns(
        reference.t.len(),
        candidate.t.len(),
        reference.columns(),
        candidate.columns(),
    )
}

/// Compares two series of the same declaration (`columns()` of a `Trace`, `SampleTrace`
/// or `LoadTrace`) of `len_ref` and `len_cand` rows, column by column, bit for bit.
pub fn compare_columns<'a>(
    len_ref: usize,
    len_cand: usize,
    reference: impl Iterator<Item = Column<'a>>,
    candidate: impl Iterator<Item = Column<'a>>,
) -> Comparison {
    let mut c = Comparison {
        periods: len_ref.min(len_cand),
        ..Comparison::default()
    };
    if len_ref != len_cand {
        c.mismatches += len_ref.abs_diff(len_cand);
        c.first = Some(("length", c.periods, len_ref as f64, len_cand as f64));
    }
    // Every column of the declaration, each value as a number (a flag as 0 or 1).
    for (ca, cb) in reference.zip(candidate) {
        let name = ca.spec.name;
        let mut max = 0.0f64;
        for k in 0..ca.values.len().min(cb.values.len()) {
            let (Some(x), Some(y)) = (ca.values.get(k), cb.values.get(k)) else {
                break;
            };
            if x.to_bits() != y.to_bits() {
                c.mismatches += 1;
                if c.first.is_none() {
                    c.first = Some((name, k, x, y));
                }
                let d = (x - y).abs();
                max = max.max(if d.is_nan() { f64::INFINITY } else { d });
            }
        }
        c.max_abs.push((name, max));
    }
    c
}

#[cfg(test)]
mod tests {
    use super::*;
    use dsa_sim::sim::trace::TraceRow;

    #[test]
    fn finds_the_first_difference() {
        let row = |k: i32| TraceRow {
            t: f64::from(k),
            phi: 0.1 * f64::from(k),
            phi_dot: 1.0,
            tau_d: 0.0,
            u: 0.0,
            duty: 0.0,
            current: 0.0,
            current_end: 0.0,
            v_terminal1: f64::NAN,
            v_terminal2: f64::NAN,
            omega_est: 0.0,
            valid: true,
            bridge_mode: 0,
            fault: 0,
        };
        let (mut a, mut short) = (Trace::default(), Trace::default());
        for k in 0..5 {
            a.push(row(k));
            if k < 4 {
                short.push(row(k));
            }
        }
        let mut b = a.clone();
        assert!(compare(&a, &b).identical());
        b.phi[3] += 1e-12;
        b.valid[4] = false;
        let c = compare(&a, &b);
        assert_eq!(c.mismatches, 2);
        assert_eq!(c.first.map(|f| (f.0, f.1)), Some(("phi", 3)));
        assert!(c.max_abs_overall() >= 1e-12);
        // One entry per declared column.
        assert_eq!(c.max_abs.len(), Trace::COLUMNS.len());
        // A shorter candidate counts its missing rows and names the length first.
        let c = compare(&a, &short);
        assert_eq!(c.mismatches, 1);
        assert_eq!(c.first.map(|f| f.0), Some("length"));
    }
}
