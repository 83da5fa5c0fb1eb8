//! Joint-space data: a vector of joint values and a table of them.

use serde::{Deserialize, Serialize};

use crate::error::RobotError;

/// Joint values (rad for revolute, m for prismatic joints), one per joint.
pub type JointVector = nalgebra::DVector<f64>;

/// Checks that `v` has `dof` entries (an output buffer: its values do not
/// matter); `what` names the argument in the error.
#[inline]
pub fn check_joint_len(what: &'static str, v: &[f64], dof: usize) -> Result<(), RobotError> {
    if v.len() != dof {
        return Err(RobotError::DofMismatch {
            what,
            expected: dof,
            got: v.len(),
        });
    }
    Ok(())
}

/// Checks that `v` has `dof` finite entries; `what` names the argument in the error.
#[inline]
pub fn check_joint_slice(what: &'static str, v: &[f64], dof: usize) -> Result<(), RobotError> {
    check_joint_len(what, v, dof)?;
    // Hot path (every dynamics call of a simulation): x·0 is 0 for a finite
    // x and NaN otherwise, so the sum is 0 exactly when all are finite. One
    // branch-free pass; the search for the index only runs on bad input.
    if v.iter().fold(0.0, |sum, x| sum + x * 0.0) == 0.0 {
        return Ok(());
    }
    match v.iter().position(|x| !x.is_finite()) {
        Some(index) => Err(RobotError::NotFinite {
            what,
            index,
            value: v[index],
        }),
        None => Ok(()),
    }
}

/// A row-major table of joint-space rows (`rows × ndof`), e.g. q at every
/// sample of a path. Plain `f64` storage, so it crosses the plugin ABI as a
/// slice.
///
/// ```
/// use rpar_sdk::JointTable;
///
/// let mut t = JointTable::zeros(2, 3);
/// t.row_mut(1).copy_from_slice(&[1.0, 2.0, 3.0]);
/// assert_eq!(t.row(1), &[1.0, 2.0, 3.0]);
/// assert_eq!(t.column(2).collect::<Vec<_>>(), vec![0.0, 3.0]);
/// ```
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, Default)]
pub struct JointTable {
    ndof: usize,
    data: Vec<f64>,
}

impl JointTable {
    /// A table of `rows` zero rows of `ndof` joints.
    pub fn zeros(rows: usize, ndof: usize) -> Self {
        Self {
            ndof,
            data: vec![0.0; rows * ndof],
        }
    }

    /// From row-major data; `None` if `data.len()` is not a multiple of `ndof`.
    pub fn from_row_major(ndof: usize, data: Vec<f64>) -> Option<Self> {
        (ndof > 0 && data.len().is_multiple_of(ndof)).then_some(Self { ndof, data })
    }

    /// From rows that must all have the same length; `None` otherwise.
    pub fn from_rows<R: AsRef<[f64]>>(rows: &[R]) -> Option<Self> {
        let ndof = rows.first()?.as_ref().len();
        let mut data = Vec::with_capacity(ndof * rows.len());
        for r in rows {
            let r = r.as_ref();
            if r.len() != ndof {
                return None;
            }
            data.extend_from_slice(r);
        }
        Self::from_row_major(ndof, data)
    }

    /// Number of joints per row.
    pub fn ndof(&self) -> usize {
        self.ndof
    }

    /// Number of rows.
    pub fn rows(&self) -> usize {
        self.data.len().checked_div(self.ndof).unwrap_or(0)
    }

    /// Row `i`. Panics if `i` is out of range, like slice indexing.
    #[inline]
    pub fn row(&self, i: usize) -> &[f64] {
        &self.data[i * self.ndof..(i + 1) * self.ndof]
    }

    /// Mutable row `i`.
    #[inline]
    pub fn row_mut(&mut self, i: usize) -> &mut [f64] {
        &mut self.data[i * self.ndof..(i + 1) * self.ndof]
    }

    /// Joint `j` over all rows.
    pub fn column(&self, j: usize) -> impl Iterator<Item = f64> + '_ {
        self.data.iter().skip(j).step_by(self.ndof.max(1)).copied()
    }

    /// Iterates over the rows.
    pub fn iter_rows(&self) -> impl Iterator<Item = &[f64]> {
        self.data.chunks_exact(self.ndof.max(1))
    }

    /// Appends a row; fails if its length differs from `ndof`.
    pub fn push_row(&mut self, row: &[f64]) -> Result<(), RobotError> {
        if self.ndof == 0 && self.data.is_empty() {
            self.ndof = row.len();
        }
        if row.len() != self.ndof {
            return Err(RobotError::DofMismatch {
                what: "row",
                expected: self.ndof,
                got: row.len(),
            });
        }
        self.data.extend_from_slice(row);
        Ok(())
    }

    /// The row-major storage.
    pub fn as_slice(&self) -> &[f64] {
        &self.data
    }

    /// Index and value of the first non-finite entry, if any.
    pub fn first_non_finite(&self) -> Option<(usize, usize, f64)> {
        let k = self.data.iter().position(|v| !v.is_finite())?;
        Some((k / self.ndof, k % self.ndof, self.data[k]))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ragged_rows_are_rejected() {
        assert!(JointTable::from_rows(&[vec![1.0, 2.0], vec![3.0]]).is_none());
        assert!(JointTable::from_row_major(0, vec![]).is_none());
        assert!(JointTable::from_row_major(2, vec![1.0, 2.0, 3.0]).is_none());
    }

    #[test]
    fn push_row_checks_length() {
        let mut t = JointTable::default();
        t.push_row(&[1.0, 2.0]).expect("first row sets ndof");
        assert_eq!(
            t.push_row(&[1.0]),
            Err(RobotError::DofMismatch {
                what: "row",
                expected: 2,
                got: 1
            })
        );
        assert_eq!(t.rows(), 1);
    }

    #[test]
    fn joint_slice_check_names_the_bad_entry() {
        assert!(check_joint_slice("q", &[0.0, 1.0], 2).is_ok());
        let err = check_joint_slice("qd", &[0.0, f64::NAN], 2).unwrap_err();
        assert!(matches!(err, RobotError::NotFinite { what: "qd", index: 1, value } if value.is_nan()));
        assert_eq!(err.to_string(), "qd[1] is not finite (NaN)");
        let err = check_joint_slice("q", &[0.0], 2).unwrap_err();
        assert_eq!(err.to_string(), "q has 1 entries, the robot has 2 joints");
    }

    #[test]
    fn joint_slice_check_accepts_every_finite_value_and_finds_each_non_finite_one() {
        let extremes = [f64::MAX, -f64::MAX, f64::MIN_POSITIVE, 5e-324, -0.0, 1e300];
        assert!(check_joint_slice("q", &extremes, extremes.len()).is_ok());
        for bad in [f64::INFINITY, f64::NEG_INFINITY, f64::NAN] {
            for index in 0..extremes.len() {
                let mut v = extremes;
                v[index] = bad;
                let err = check_joint_slice("q", &v, v.len()).unwrap_err();
                assert!(matches!(err, RobotError::NotFinite { what: "q", index: i, .. } if i == index), "{bad} at {index}: {err}");
            }
        }
    }
}
