//! Particle ids: unique over a run, in order of creation, 4 bytes a particle while they
//! fit.
//!
//! An id is a `u64` to every reader ([`Ids::get`], [`Ids::iter`], [`Ids::to_vec`]); the
//! column stores `u32` values until an id above `u32::MAX` (4.29e9) is pushed, and widens
//! to `u64` then, once, keeping every value. A run that creates fewer than 4.29e9
//! particles (all but the longest injection runs) never widens, and saves 4 bytes a
//! particle on the store's 58 (pos 24, vel 24, id 8, species 2).

/// The id column of a particle store: `u32` values while every id fits, `u64` after.
#[derive(Clone, Debug)]
pub enum Ids {
    /// Every id is at most `u32::MAX`.
    Narrow(Vec<u32>),
    /// Some id was above `u32::MAX`.
    Wide(Vec<u64>),
}

impl Default for Ids {
    fn default() -> Self {
        Ids::Narrow(Vec::new())
    }
}

impl PartialEq for Ids {
    /// Equal when they hold the same ids in the same order, whatever their width.
    fn eq(&self, other: &Self) -> bool {
        self.len() == other.len() && self.iter().eq(other.iter())
    }
}

/// Runs `$e` with `$v` bound to the column's vector, `&mut Vec<u32>` or `&mut Vec<u64>`
/// (or shared, as `$ids` is): for code generic over the element type (permutations,
/// compactions).
macro_rules! on_ids {
    ($ids:expr, $v:ident => $e:expr) => {
        match $ids {
            $crate::ids::Ids::Narrow($v) => $e,
            $crate::ids::Ids::Wide($v) => $e,
        }
    };
}
pub(crate) use on_ids;

impl Ids {
    /// The column of `ids`, narrow if every id fits in a `u32`.
    pub fn from_vec(ids: Vec<u64>) -> Self {
        if ids.iter().all(|&i| i <= u32::MAX as u64) {
            Ids::Narrow(ids.into_iter().map(|i| i as u32).collect())
        } else {
            Ids::Wide(ids)
        }
    }

    /// Number of ids.
    #[inline]
    pub fn len(&self) -> usize {
        on_ids!(self, v => v.len())
    }

    /// Whether the column is empty.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Bytes an id takes: 4 (narrow) or 8 (wide).
    pub fn width(&self) -> usize {
        match self {
            Ids::Narrow(_) => 4,
            Ids::Wide(_) => 8,
        }
    }

    /// Bytes held (capacity times width).
    pub fn bytes(&self) -> usize {
        on_ids!(self, v => v.capacity()) * self.width()
    }

    /// The id of particle `i`.
    #[inline]
    pub fn get(&self, i: usize) -> u64 {
        match self {
            Ids::Narrow(v) => v[i] as u64,
            Ids::Wide(v) => v[i],
        }
    }

    /// Reserves room for `n` more ids.
    pub fn reserve(&mut self, n: usize) {
        on_ids!(self, v => v.reserve(n))
    }

    /// Appends `id`, widening the column first if it does not fit in a `u32`.
    pub fn push(&mut self, id: u64) {
        match self {
            Ids::Narrow(v) if id <= u32::MAX as u64 => v.push(id as u32),
            Ids::Narrow(v) => {
                let mut w: Vec<u64> = Vec::with_capacity(v.capacity().max(v.len() + 1));
                w.extend(v.iter().map(|&i| i as u64));
                w.push(id);
                *self = Ids::Wide(w);
            }
            Ids::Wide(v) => v.push(id),
        }
    }

    /// The ids, in order.
    pub fn iter(&self) -> impl ExactSizeIterator<Item = u64> + Clone + '_ {
        let (a, b): (&[u32], &[u64]) = match self {
            Ids::Narrow(v) => (v, &[]),
            Ids::Wide(v) => (&[], v),
        };
        // one of the two is empty
        IdIter { a, b }
    }

    /// The ids as `u64` values.
    pub fn to_vec(&self) -> Vec<u64> {
        self.iter().collect()
    }
}

/// Iterator over a column of either width.
#[derive(Clone)]
struct IdIter<'a> {
    a: &'a [u32],
    b: &'a [u64],
}

impl Iterator for IdIter<'_> {
    type Item = u64;
    #[inline]
    fn next(&mut self) -> Option<u64> {
        if let Some((&x, rest)) = self.a.split_first() {
            self.a = rest;
            Some(x as u64)
        } else if let Some((&x, rest)) = self.b.split_first() {
            self.b = rest;
            Some(x)
        } else {
            None
        }
    }
    fn size_hint(&self) -> (usize, Option<usize>) {
        let n = self.a.len() + self.b.len();
        (n, Some(n))
    }
}

impl ExactSizeIterator for IdIter<'_> {}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn narrow_until_an_id_does_not_fit_then_wide_with_every_value_kept() {
        let mut ids = Ids::default();
        for i in [0u64, 7, u32::MAX as u64] {
            ids.push(i);
        }
        assert_eq!(ids.width(), 4);
        assert_eq!(ids.to_vec(), vec![0, 7, u32::MAX as u64]);
        ids.push(u32::MAX as u64 + 1);
        assert_eq!(ids.width(), 8);
        ids.push(3);
        assert_eq!(ids.to_vec(), vec![0, 7, 4294967295, 4294967296, 3]);
        assert_eq!(ids.get(3), 4294967296);
        assert_eq!(ids.iter().len(), 5);
        // equal by value across widths
        let narrow = Ids::from_vec(vec![1, 2, 3]);
        let wide = Ids::Wide(vec![1, 2, 3]);
        assert_eq!(narrow.width(), 4);
        assert_eq!(narrow, wide);
        assert_ne!(narrow, Ids::Wide(vec![1, 2]));
        assert_eq!(Ids::from_vec(vec![1, 1 << 40]).width(), 8);
    }
}
