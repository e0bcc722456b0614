//! Small statistics over measured values, shared by the benchmarks of both processes.

/// The median of the finite values in `values` (`None` when there are none). The slice is
/// reordered: its finite values come first, sorted.
pub fn median(values: &mut [f64]) -> Option<f64> {
    // Move the finite values to the front, then sort them.
    let mut n = 0;
    for i in 0..values.len() {
        if values[i].is_finite() {
            values.swap(n, i);
            n += 1;
        }
    }
    let v = &mut values[..n];
    if v.is_empty() {
        return None;
    }
    v.sort_unstable_by(f64::total_cmp);
    Some(if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    })
}

#[cfg(test)]
mod tests {
    use super::median;

    #[test]
    fn odd_even_empty_and_non_finite() {
        assert_eq!(median(&mut [3.0, 1.0, 2.0]), Some(2.0));
        assert_eq!(median(&mut [4.0, 1.0, 3.0, 2.0]), Some(2.5));
        assert_eq!(median(&mut []), None);
        assert_eq!(median(&mut [f64::NAN, f64::INFINITY]), None);
        assert_eq!(
            median(&mut [f64::NAN, 5.0, 1.0, f64::NEG_INFINITY]),
            Some(3.0)
        );
    }
}
