//! Sampled curves y(x) — force–displacement, stress–strain — and the distances between them used
//! for calibration.
//!
//! Between samples a curve is linear. Outside its range it holds its end values: a simulated
//! single-particle test stops shortly after the break, at a force near zero, and comparing it with
//! a longer measured curve must see that near-zero force rather than fail or extrapolate a slope.

#[derive(Clone, Debug, PartialEq)]
pub struct Curve {
    pub x: Vec<f64>,
    pub y: Vec<f64>,
    /// Column names for CSV headers, with units, e.g. `displacement_m`.
    pub names: [String; 2],
}

impl Curve {
    pub fn new(x: Vec<f64>, y: Vec<f64>) -> Result<Self, String> {
        Self::named(x, y, "x", "y")
    }

    pub fn named(x: Vec<f64>, y: Vec<f64>, x_name: &str, y_name: &str) -> Result<Self, String> {
        if x.len() != y.len() {
            return Err(format!(
                "x has {} values and y has {}: they must be equally long",
                x.len(),
                y.len()
            ));
        }
        if x.is_empty() {
            return Err("a curve needs at least one point".into());
        }
        if let Some(k) = x
            .iter()
            .zip(&y)
            .position(|(a, b)| !a.is_finite() || !b.is_finite())
        {
            return Err(format!("point {k} = ({}, {}) is not finite", x[k], y[k]));
        }
        Ok(Curve {
            x,
            y,
            names: [x_name.to_string(), y_name.to_string()],
        })
    }

    /// Interpolation needs x in order; equal neighbours (a vertical step) are allowed.
    fn check_sorted(&self) -> Result<(), String> {
        match self.x.windows(2).position(|w| w[1] < w[0]) {
            Some(k) => Err(format!(
                "x must not decrease to interpolate the curve, but x[{}] = {} < x[{k}] = {}",
                k + 1,
                self.x[k + 1],
                self.x[k]
            )),
            None => Ok(()),
        }
    }

    /// y at `x`: linear between samples, the end values outside the range. Needs sorted x.
    fn at(&self, x: f64) -> f64 {
        let n = self.x.len();
        if x <= self.x[0] {
            return self.y[0];
        }
        if x >= self.x[n - 1] {
            return self.y[n - 1];
        }
        // First sample strictly beyond x; 1 ≤ k < n because x lies inside the range.
        let k = self.x.partition_point(|&xi| xi <= x);
        let (x0, x1, y0, y1) = (self.x[k - 1], self.x[k], self.y[k - 1], self.y[k]);
        y0 + (y1 - y0) * (x - x0) / (x1 - x0)
    }

    /// The curve sampled at `grid`.
    pub fn resample(&self, grid: &[f64]) -> Result<Curve, String> {
        self.check_sorted()?;
        let y = grid.iter().map(|&x| self.at(x)).collect();
        let names = self.names.clone();
        Curve::named(grid.to_vec(), y, &names[0], &names[1])
    }

    /// The first point of largest y: (index, x, y).
    pub fn peak(&self) -> (usize, f64, f64) {
        let k = (0..self.y.len()).fold(0, |best, k| if self.y[k] > self.y[best] { k } else { best });
        (k, self.x[k], self.y[k])
    }
}

/// ‖y_a − y_b‖₂ over the grid points: the curves compared at matched abscissae, as the source
/// papers compare measured and simulated force at matched displacements.
pub fn l2_distance(a: &Curve, b: &Curve, grid: &[f64]) -> Result<f64, String> {
    if grid.is_empty() {
        return Err("the grid is empty".into());
    }
    let (ra, rb) = (a.resample(grid)?, b.resample(grid)?);
    Ok(ra
        .y
        .iter()
        .zip(&rb.y)
        .map(|(p, q)| (p - q) * (p - q))
        .sum::<f64>()
        .sqrt())
}

/// `n` evenly spaced values from `a` to `b`, both included.
pub fn linspace(a: f64, b: f64, n: usize) -> Result<Vec<f64>, String> {
    if n < 2 {
        return Err(format!("linspace needs at least 2 points, got {n}"));
    }
    if !a.is_finite() || !b.is_finite() {
        return Err(format!("linspace ends must be finite, got {a} and {b}"));
    }
    Ok((0..n).map(|k| a + (b - a) * k as f64 / (n - 1) as f64).collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn c(x: &[f64], y: &[f64]) -> Curve {
        Curve::new(x.to_vec(), y.to_vec()).unwrap()
    }

    #[test]
    fn interpolates_linearly_and_holds_the_ends() {
        let k = c(&[0.0, 1.0, 3.0], &[0.0, 2.0, 0.0]);
        let r = k.resample(&[-1.0, 0.5, 1.0, 2.0, 5.0]).unwrap();
        assert_eq!(r.y, vec![0.0, 1.0, 2.0, 1.0, 0.0]);
    }

    #[test]
    fn l2_of_a_constant_offset_is_offset_times_root_n() {
        let a = c(&[0.0, 1.0], &[1.0, 1.0]);
        let b = c(&[0.0, 1.0], &[3.0, 3.0]);
        let grid = linspace(0.0, 1.0, 9).unwrap();
        assert!((l2_distance(&a, &b, &grid).unwrap() - 2.0 * 3.0).abs() < 1e-12);
        assert_eq!(l2_distance(&a, &a, &grid).unwrap(), 0.0);
    }

    #[test]
    fn rejects_bad_input() {
        assert!(Curve::new(vec![0.0], vec![])
            .unwrap_err()
            .contains("equally long"));
        assert!(Curve::new(vec![0.0, f64::NAN], vec![1.0, 2.0])
            .unwrap_err()
            .contains("point 1"));
        let back = c(&[0.0, 2.0, 1.0], &[0.0, 1.0, 2.0]);
        assert!(back.resample(&[0.5]).unwrap_err().contains("x[2] = 1 < x[1] = 2"));
        assert!(linspace(0.0, 1.0, 1).is_err());
    }

    #[test]
    fn peak_is_the_first_maximum() {
        assert_eq!(
            c(&[0.0, 1.0, 2.0, 3.0], &[1.0, 5.0, 5.0, 2.0]).peak(),
            (1, 1.0, 5.0)
        );
    }
}
