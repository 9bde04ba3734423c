//! Compressed sparse rows: a flat adjacency list.

/// A list of lists stored as two flat arrays: row `i` is `items[offsets[i]..offsets[i + 1]]`.
///
/// Used for every per-vertex adjacency (incident faces, one-ring neighbours) so that a mesh of a
/// million vertices costs two allocations, not a million.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Csr {
    offsets: Vec<usize>,
    items: Vec<u32>,
}

impl Csr {
    /// Builds rows from `(row, item)` pairs in two counting passes; items keep their order of
    /// appearance within a row.
    pub fn from_pairs(rows: usize, pairs: impl Iterator<Item = (u32, u32)> + Clone) -> Self {
        let mut offsets = vec![0usize; rows + 1];
        for (r, _) in pairs.clone() {
            offsets[r as usize + 1] += 1;
        }
        for i in 0..rows {
            offsets[i + 1] += offsets[i];
        }
        let mut fill = offsets.clone();
        let mut items = vec![0u32; offsets[rows]];
        for (r, it) in pairs {
            let slot = &mut fill[r as usize];
            items[*slot] = it;
            *slot += 1;
        }
        Self { offsets, items }
    }

    /// Builds from explicit rows.
    pub fn from_rows<I, R>(rows: I) -> Self
    where
        I: IntoIterator<Item = R>,
        R: IntoIterator<Item = u32>,
    {
        let mut offsets = vec![0usize];
        let mut items = Vec::new();
        for r in rows {
            items.extend(r);
            offsets.push(items.len());
        }
        Self { offsets, items }
    }

    /// Builds from a fixed-stride table: row `i` is the entries of
    /// `table[i * stride .. (i + 1) * stride]` before the first `pad` (all of them when there
    /// is none). The rows are moved to the front of `table` in place, so no second array of
    /// the items is made.
    ///
    /// # Panics
    /// If `stride` is 0 or does not divide `table.len()`.
    pub fn from_padded(mut table: Vec<u32>, stride: usize, pad: u32) -> Self {
        assert!(
            stride > 0 && table.len().is_multiple_of(stride),
            "stride {stride} does not divide the table's {} entries",
            table.len()
        );
        let rows = table.len() / stride;
        let mut offsets = Vec::with_capacity(rows + 1);
        offsets.push(0);
        let mut len = 0;
        for r in 0..rows {
            for k in r * stride..(r + 1) * stride {
                let item = table[k];
                if item == pad {
                    break;
                }
                // `len <= k`: the write never passes the entries still to be read.
                table[len] = item;
                len += 1;
            }
            offsets.push(len);
        }
        table.truncate(len);
        table.shrink_to_fit();
        Self {
            offsets,
            items: table,
        }
    }

    /// Number of rows.
    pub fn rows(&self) -> usize {
        self.offsets.len() - 1
    }

    /// Row `i`.
    #[inline]
    pub fn row(&self, i: usize) -> &[u32] {
        &self.items[self.offsets[i]..self.offsets[i + 1]]
    }

    /// The rows within `rings` steps of row `v` read as a graph (row `i` lists the neighbours
    /// of `i`), `v` first, then ring by ring (breadth first), into `out`; neighbours that are
    /// not rows themselves are left out. Membership is a scan of `out` while it holds at most
    /// [`Csr::SCAN_LIMIT`] rows (the few dozen of a regular mesh's rings, with no buffer over
    /// all rows; [`crate::geometry::Topology::k_ring_into`] marks visits in one instead), and
    /// a hash set beyond, so that the cost stays linear in the rows visited where a vertex of
    /// high valence lies within reach.
    ///
    /// ```
    /// use curvest::geometry::Csr;
    /// // a path 0 - 1 - 2 - 3
    /// let g = Csr::from_rows(vec![vec![1], vec![0, 2], vec![1, 3], vec![2]]);
    /// let mut out = Vec::new();
    /// g.rings_into(1, 1, &mut out);
    /// assert_eq!(out, vec![1, 0, 2]);
    /// g.rings_into(0, 2, &mut out);
    /// assert_eq!(out, vec![0, 1, 2]);
    /// ```
    pub fn rings_into(&self, v: u32, rings: usize, out: &mut Vec<u32>) {
        self.rings_into_capped(v, rings, usize::MAX, out);
    }

    /// Rows up to which [`Csr::rings_into`] tests membership by scanning its output.
    pub const SCAN_LIMIT: usize = 64;

    /// [`Csr::rings_into`], stopping once `out` holds `cap` rows: returns `false` if it
    /// stopped there (then `out` holds the first `cap` rows in breadth-first order), `true`
    /// if the rings are complete.
    pub fn rings_into_capped(&self, v: u32, rings: usize, cap: usize, out: &mut Vec<u32>) -> bool {
        out.clear();
        out.push(v);
        let mut seen: Option<std::collections::HashSet<u32>> = None;
        let mut from = 0;
        for _ in 0..rings {
            let to = out.len();
            for i in from..to {
                let row = self.row(out[i] as usize);
                // A row's items are distinct, so a row longer than the cap overflows it.
                if row.len() > cap {
                    return false;
                }
                for &y in row {
                    if (y as usize) >= self.rows() {
                        continue;
                    }
                    if seen.is_none() && out.len() > Self::SCAN_LIMIT {
                        seen = Some(out.iter().copied().collect());
                    }
                    let new = match &mut seen {
                        Some(s) => s.insert(y),
                        None => !out.contains(&y),
                    };
                    if new {
                        if out.len() >= cap {
                            return false;
                        }
                        out.push(y);
                    }
                }
            }
            from = to;
        }
        true
    }

    /// Total number of items over all rows.
    pub fn total(&self) -> usize {
        self.items.len()
    }
}

#[cfg(test)]
mod tests {
    use super::Csr;

    /// `from_padded` gives the rows of `from_rows` for full rows, short rows, empty rows and a
    /// pad at the first entry.
    #[test]
    fn from_padded_is_from_rows() {
        const P: u32 = u32::MAX;
        let table = vec![1, 2, 3, 4, P, P, P, P, P, 5, 6, P, 7, 8, 9];
        let rows: Vec<Vec<u32>> = vec![vec![1, 2, 3], vec![4], vec![], vec![5, 6], vec![7, 8, 9]];
        assert_eq!(Csr::from_padded(table, 3, P), Csr::from_rows(rows));
        assert_eq!(
            Csr::from_padded(Vec::new(), 2, P),
            Csr::from_rows(Vec::<Vec<u32>>::new())
        );
    }
}
