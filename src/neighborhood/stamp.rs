//! Stamp-marked sets: membership flags over a large index range, cleared in O(1).

/// A set of indices in `0..len` that is emptied in constant time.
///
/// Each slot holds the stamp of the last generation that inserted it; [`StampSet::clear`]
/// advances the generation, which empties the set without touching the slots (a full reset
/// happens once every `u32::MAX` clears). This is the per-thread scratch that lets per-vertex
/// region growing run over a mesh of millions of vertices without `O(#V)` work per vertex.
///
/// ```
/// use curvest::neighborhood::StampSet;
/// let mut s = StampSet::new(10);
/// assert!(s.insert(3) && !s.insert(3) && s.contains(3));
/// s.clear();
/// assert!(!s.contains(3));
/// ```
#[derive(Clone, Debug)]
pub struct StampSet {
    marks: Vec<u32>,
    stamp: u32,
}

impl StampSet {
    /// An empty set over `0..len`.
    pub fn new(len: usize) -> Self {
        Self {
            marks: vec![0; len],
            stamp: 1,
        }
    }

    /// The size of the index range.
    pub fn capacity(&self) -> usize {
        self.marks.len()
    }

    /// Empties the set in `O(1)` (amortised).
    #[inline]
    pub fn clear(&mut self) {
        if self.stamp == u32::MAX {
            self.marks.fill(0);
            self.stamp = 0;
        }
        self.stamp += 1;
    }

    /// Inserts `i`; returns whether it was absent.
    #[inline]
    pub fn insert(&mut self, i: usize) -> bool {
        let fresh = self.marks[i] != self.stamp;
        self.marks[i] = self.stamp;
        fresh
    }

    /// Whether `i` is in the set.
    #[inline]
    pub fn contains(&self, i: usize) -> bool {
        self.marks[i] == self.stamp
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wraparound_resets() {
        let mut s = StampSet::new(4);
        s.stamp = u32::MAX;
        s.insert(1);
        s.clear();
        assert!(!s.contains(1));
        assert!(s.insert(2));
        assert!(!s.contains(0));
    }
}
