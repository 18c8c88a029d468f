//! Small dense linear algebra for the steady-state analysis: matrices of a few rows (a
//! reduced state has at most [`crate::run::MAX_START`] components), solved by Gaussian
//! elimination with partial pivoting, their eigenvalues by the Francis double-shift QR
//! algorithm on the Hessenberg form (Wilkinson & Reinsch, *Handbook for Automatic
//! Computation* II, 1971: `elmhes` and `hqr`). Nothing here is fast or clever: the matrices
//! are tiny, and every number in them costs whole simulated periods.

/// A square matrix, row-major.
#[derive(Clone, Debug, PartialEq)]
pub struct Matrix {
    n: usize,
    a: Vec<f64>,
}

impl Matrix {
    /// The `n × n` zero matrix.
    pub fn zeros(n: usize) -> Matrix {
        Matrix {
            n,
            a: vec![0.0; n * n],
        }
    }

    /// From rows.
    pub fn from_rows(rows: &[Vec<f64>]) -> Matrix {
        let n = rows.len();
        let mut m = Matrix::zeros(n);
        for (i, r) in rows.iter().enumerate() {
            assert_eq!(r.len(), n, "a square matrix");
            m.a[i * n..(i + 1) * n].copy_from_slice(r);
        }
        m
    }

    /// Its size.
    pub fn len(&self) -> usize {
        self.n
    }

    /// Whether it is 0 × 0.
    pub fn is_empty(&self) -> bool {
        self.n == 0
    }

    /// Entry `(i, j)`.
    pub fn get(&self, i: usize, j: usize) -> f64 {
        self.a[i * self.n + j]
    }

    /// Set entry `(i, j)`.
    pub fn set(&mut self, i: usize, j: usize, v: f64) {
        self.a[i * self.n + j] = v;
    }

    /// Column `j` set to `v`.
    pub fn set_column(&mut self, j: usize, v: &[f64]) {
        for (i, &x) in v.iter().enumerate() {
            self.set(i, j, x);
        }
    }

    /// The solution `x` of `self · x = b`, or `None` where the matrix is singular to working
    /// precision.
    pub fn solve(&self, b: &[f64]) -> Option<Vec<f64>> {
        let n = self.n;
        let mut a = self.a.clone();
        let mut x = b.to_vec();
        let scale = a.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        if scale == 0.0 || !scale.is_finite() {
            return None;
        }
        eliminate(n, &mut a, &mut x, 1e-14 * scale)?;
        for k in (0..n).rev() {
            let s: f64 = (k + 1..n).map(|j| a[k * n + j] * x[j]).sum();
            x[k] = (x[k] - s) / a[k * n + k];
        }
        x.iter().all(|v| v.is_finite()).then_some(x)
    }

    /// The determinant of `self + c·I`.
    pub fn shifted_det(&self, c: f64) -> f64 {
        let n = self.n;
        let mut a = self.a.clone();
        for i in 0..n {
            a[i * n + i] += c;
        }
        eliminate(n, &mut a, &mut [], 0.0).unwrap_or(0.0)
    }

    /// The eigenvalues as `(re, im)` pairs, largest modulus first (a complex pair with its
    /// positive imaginary part first); `None` where the QR iteration does not converge.
    pub fn eigenvalues(&self) -> Option<Vec<(f64, f64)>> {
        let n = self.n;
        if n == 0 {
            return Some(Vec::new());
        }
        let mut a: Vec<Vec<f64>> = (0..n)
            .map(|i| self.a[i * n..(i + 1) * n].to_vec())
            .collect();
        hessenberg(&mut a);
        let mut out = hqr(&mut a)?;
        out.sort_by(|x, y| {
            let (mx, my) = (x.0.hypot(x.1), y.0.hypot(y.1));
            my.total_cmp(&mx).then(y.1.total_cmp(&x.1))
        });
        Some(out)
    }
}

/// Gaussian elimination with partial pivoting of the `n × n` row-major `a` to upper
/// triangular form, the same row operations applied to `rhs` (empty: none); the determinant,
/// or `None` at a pivot of size `tiny` or less.
fn eliminate(n: usize, a: &mut [f64], rhs: &mut [f64], tiny: f64) -> Option<f64> {
    let mut det = 1.0;
    for k in 0..n {
        let p = (k..n)
            .max_by(|&i, &j| a[i * n + k].abs().total_cmp(&a[j * n + k].abs()))
            .expect("a row");
        if a[p * n + k].abs() <= tiny {
            return None;
        }
        if p != k {
            for j in 0..n {
                a.swap(k * n + j, p * n + j);
            }
            if !rhs.is_empty() {
                rhs.swap(k, p);
            }
            det = -det;
        }
        det *= a[k * n + k];
        for i in k + 1..n {
            let f = a[i * n + k] / a[k * n + k];
            for j in k..n {
                a[i * n + j] -= f * a[k * n + j];
            }
            if !rhs.is_empty() {
                rhs[i] -= f * rhs[k];
            }
        }
    }
    Some(det)
}

/// Reduce `a` to upper Hessenberg form by stabilized elementary similarity transformations
/// (`elmhes`).
fn hessenberg(a: &mut [Vec<f64>]) {
    let n = a.len();
    for m in 1..n.saturating_sub(1) {
        let mut x = 0.0f64;
        let mut i = m;
        for j in m..n {
            if a[j][m - 1].abs() > x.abs() {
                x = a[j][m - 1];
                i = j;
            }
        }
        if i != m {
            a.swap(i, m);
            for row in a.iter_mut() {
                row.swap(i, m);
            }
        }
        if x != 0.0 {
            for i in m + 1..n {
                let mut y = a[i][m - 1];
                if y != 0.0 {
                    y /= x;
                    a[i][m - 1] = y;
                    for j in m..n {
                        a[i][j] -= y * a[m][j];
                    }
                    for row in a.iter_mut() {
                        row[m] += y * row[i];
                    }
                }
            }
        }
    }
    for i in 2..n {
        for j in 0..i - 1 {
            a[i][j] = 0.0;
        }
    }
}

/// The eigenvalues of an upper Hessenberg matrix by the Francis double-shift QR iteration
/// (`hqr`); `a` is destroyed.
fn hqr(a: &mut [Vec<f64>]) -> Option<Vec<(f64, f64)>> {
    let n = a.len();
    let mut wr = vec![0.0; n];
    let mut wi = vec![0.0; n];
    let mut anorm = 0.0;
    for i in 0..n {
        for j in i.saturating_sub(1)..n {
            anorm += a[i][j].abs();
        }
    }
    let mut nn = n as isize - 1;
    let mut t = 0.0;
    let (mut p, mut q, mut r): (f64, f64, f64);
    while nn >= 0 {
        let mut its = 0;
        loop {
            // Look for a single small subdiagonal element.
            let mut l = nn;
            while l >= 1 {
                let s = a[l as usize - 1][l as usize - 1].abs() + a[l as usize][l as usize].abs();
                let s = if s == 0.0 { anorm } else { s };
                if a[l as usize][l as usize - 1].abs() + s == s {
                    a[l as usize][l as usize - 1] = 0.0;
                    break;
                }
                l -= 1;
            }
            let nu = nn as usize;
            let x = a[nu][nu];
            if l == nn {
                wr[nu] = x + t;
                wi[nu] = 0.0;
                nn -= 1;
                break;
            }
            let y = a[nu - 1][nu - 1];
            let w = a[nu][nu - 1] * a[nu - 1][nu];
            if l == nn - 1 {
                p = 0.5 * (y - x);
                q = p * p + w;
                let z = q.abs().sqrt();
                let x = x + t;
                if q >= 0.0 {
                    let z = p + z.copysign(p);
                    wr[nu - 1] = x + z;
                    wr[nu] = if z != 0.0 { x - w / z } else { x + z };
                    wi[nu - 1] = 0.0;
                    wi[nu] = 0.0;
                } else {
                    wr[nu - 1] = x + p;
                    wr[nu] = x + p;
                    wi[nu - 1] = -z;
                    wi[nu] = z;
                }
                nn -= 2;
                break;
            }
            if its == 60 {
                return None;
            }
            let (mut x, mut y, mut w) = (x, y, w);
            if its == 10 || its == 20 {
                // An exceptional shift.
                t += x;
                for i in 0..=nu {
                    a[i][i] -= x;
                }
                let s = a[nu][nu - 1].abs() + a[nu - 1][nu - 2].abs();
                x = 0.75 * s;
                y = x;
                w = -0.4375 * s * s;
            }
            its += 1;
            let l = l as usize;
            // Look for two consecutive small subdiagonal elements.
            let mut m = nu - 2;
            loop {
                let z = a[m][m];
                let r2 = x - z;
                let s2 = y - z;
                p = (r2 * s2 - w) / a[m + 1][m] + a[m][m + 1];
                q = a[m + 1][m + 1] - z - r2 - s2;
                r = a[m + 2][m + 1];
                let s = p.abs() + q.abs() + r.abs();
                p /= s;
                q /= s;
                r /= s;
                if m == l {
                    break;
                }
                let u = a[m][m - 1].abs() * (q.abs() + r.abs());
                let v = p.abs() * (a[m - 1][m - 1].abs() + z.abs() + a[m + 1][m + 1].abs());
                if u + v == v {
                    break;
                }
                m -= 1;
            }
            for i in m + 2..=nu {
                a[i][i - 2] = 0.0;
                if i != m + 2 {
                    a[i][i - 3] = 0.0;
                }
            }
            // A double QR step on rows l..=nn and columns m..=nn.
            let mut k = m;
            while k < nu {
                if k != m {
                    p = a[k][k - 1];
                    q = a[k + 1][k - 1];
                    r = if k != nu - 1 { a[k + 2][k - 1] } else { 0.0 };
                    x = p.abs() + q.abs() + r.abs();
                    if x != 0.0 {
                        p /= x;
                        q /= x;
                        r /= x;
                    }
                }
                let s = (p * p + q * q + r * r).sqrt().copysign(p);
                if s != 0.0 {
                    if k == m {
                        if l != m {
                            a[k][k - 1] = -a[k][k - 1];
                        }
                    } else {
                        a[k][k - 1] = -s * x;
                    }
                    p += s;
                    x = p / s;
                    y = q / s;
                    let z = r / s;
                    q /= p;
                    r /= p;
                    for j in k..=nu {
                        let mut pp = a[k][j] + q * a[k + 1][j];
                        if k != nu - 1 {
                            pp += r * a[k + 2][j];
                            a[k + 2][j] -= pp * z;
                        }
                        a[k + 1][j] -= pp * y;
                        a[k][j] -= pp * x;
                    }
                    let mmin = if nu < k + 3 { nu } else { k + 3 };
                    for i in l..=mmin {
                        let mut pp = x * a[i][k] + y * a[i][k + 1];
                        if k != nu - 1 {
                            pp += z * a[i][k + 2];
                            a[i][k + 2] -= pp * r;
                        }
                        a[i][k + 1] -= pp * q;
                        a[i][k] -= pp;
                    }
                }
                k += 1;
            }
        }
    }
    Some(wr.into_iter().zip(wi).collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: (f64, f64), b: (f64, f64)) -> bool {
        (a.0 - b.0).abs() < 1e-12 && (a.1 - b.1).abs() < 1e-12
    }

    #[test]
    fn solves_a_system() {
        let m = Matrix::from_rows(&[
            vec![0.0, 2.0, 1.0],
            vec![1.0, 1.0, 0.0],
            vec![3.0, 0.0, 1.0],
        ]);
        let x = m.solve(&[5.0, 3.0, 4.0]).unwrap();
        for (a, b) in x.iter().zip([1.0, 2.0, 1.0]) {
            assert!((a - b).abs() < 1e-14, "{x:?}");
        }
        assert_eq!(Matrix::zeros(2).solve(&[1.0, 1.0]), None);
        // det = 0·(1·1 − 0·0) − 2·(1·1 − 0·3) + 1·(1·0 − 1·3) = −5.
        assert!((m.shifted_det(0.0) + 5.0).abs() < 1e-14);
    }

    #[test]
    fn eigenvalues_of_known_matrices() {
        // A rotation by 0.3 rad scaled by 0.9: 0.9·e^{±0.3i}.
        let (c, s) = (0.9 * 0.3f64.cos(), 0.9 * 0.3f64.sin());
        let m = Matrix::from_rows(&[vec![c, -s], vec![s, c]]);
        let e = m.eigenvalues().unwrap();
        assert!(close(e[0], (c, s)) && close(e[1], (c, -s)), "{e:?}");
        // A companion matrix of (x − 1)(x + 2)(x − 0.5)(x² + 1) = x⁵ + 0.5x⁴ − 1.5x³ +
        // 1.5x² − 2.5x + 1: the roots 1, −2, 0.5, ±i.
        let coeffs = [0.5, -1.5, 1.5, -2.5, 1.0];
        let mut rows = vec![vec![0.0; 5]; 5];
        for (j, c) in coeffs.iter().enumerate() {
            rows[0][j] = -c;
        }
        for i in 1..5 {
            rows[i][i - 1] = 1.0;
        }
        let e = Matrix::from_rows(&rows).eigenvalues().unwrap();
        let want = [(-2.0, 0.0), (0.0, 1.0), (0.0, -1.0), (1.0, 0.0), (0.5, 0.0)];
        for w in want {
            assert!(
                e.iter()
                    .any(|v| (v.0 - w.0).abs() < 1e-10 && (v.1 - w.1).abs() < 1e-10),
                "{w:?} in {e:?}"
            );
        }
        assert!(e[0].0 < -1.9, "the largest modulus first: {e:?}");
        // Triangular: the diagonal.
        let m = Matrix::from_rows(&[
            vec![0.2, 5.0, 1.0],
            vec![0.0, -0.7, 3.0],
            vec![0.0, 0.0, 0.0],
        ]);
        let e = m.eigenvalues().unwrap();
        assert!(close(e[0], (-0.7, 0.0)) && close(e[1], (0.2, 0.0)) && close(e[2], (0.0, 0.0)));
    }
}
