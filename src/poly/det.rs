//! Small dense determinants (n ≤ 6) by Gaussian elimination with partial pivoting.

/// Determinant of the n×n matrix formed by columns `cols` of the column-major n-row matrix `a`,
/// by Gaussian elimination with partial pivoting (n ≤ 6).
#[inline]
pub fn det_columns(a: &[f64], n: usize, cols: &[usize]) -> f64 {
    let mut m = [[0.0f64; 6]; 6];
    for (j, &c) in cols.iter().enumerate() {
        for i in 0..n {
            m[i][j] = a[c * n + i];
        }
    }
    det_in_place(&mut m, n)
}

/// Determinant of the leading n×n block of `m`, destroying it.
#[inline]
pub fn det_in_place(m: &mut [[f64; 6]; 6], n: usize) -> f64 {
    let mut det = 1.0;
    for k in 0..n {
        let mut p = k;
        let mut best = m[k][k].abs();
        for (i, row) in m.iter().enumerate().take(n).skip(k + 1) {
            if row[k].abs() > best {
                best = row[k].abs();
                p = i;
            }
        }
        if best == 0.0 {
            return 0.0;
        }
        if p != k {
            m.swap(p, k);
            det = -det;
        }
        let piv = m[k][k];
        det *= piv;
        let pivot_row = m[k];
        for row in m.iter_mut().take(n).skip(k + 1) {
            let f = row[k] / piv;
            if f != 0.0 {
                for j in k + 1..n {
                    row[j] -= f * pivot_row[j];
                }
            }
        }
    }
    det
}
