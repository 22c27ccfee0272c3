//! Disjoint sets over `0..n`.

/// A union-find forest over `0..n`, with path halving. [`UnionFind::union`] makes the lower
/// root the root of the union, so the roots (and anything numbered from them) do not depend on
/// the order the unions come in.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct UnionFind {
    parent: Vec<usize>,
}

impl UnionFind {
    /// `n` singletons.
    pub fn new(n: usize) -> Self {
        UnionFind {
            parent: (0..n).collect(),
        }
    }

    /// The root of `x`'s set.
    pub fn find(&mut self, mut x: usize) -> usize {
        while self.parent[x] != x {
            self.parent[x] = self.parent[self.parent[x]];
            x = self.parent[x];
        }
        x
    }

    /// Joins the sets of `a` and `b` under the lower of their roots; whether they were apart.
    pub fn union(&mut self, a: usize, b: usize) -> bool {
        let (ra, rb) = (self.find(a), self.find(b));
        if ra == rb {
            return false;
        }
        self.parent[ra.max(rb)] = ra.min(rb);
        true
    }

    /// Puts the set whose root is `root` under the set of `keep`, whose root becomes the
    /// union's: for a caller that decides which root names the union.
    pub fn attach(&mut self, root: usize, keep: usize) {
        let keep = self.find(keep);
        if keep != root {
            self.parent[root] = keep;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unions_take_the_lower_root_whatever_the_order() {
        let mut a = UnionFind::new(6);
        let mut b = UnionFind::new(6);
        for (x, y) in [(4, 5), (1, 4), (2, 3)] {
            a.union(x, y);
        }
        for (x, y) in [(2, 3), (5, 1), (4, 5)] {
            b.union(x, y);
        }
        let roots = |u: &mut UnionFind| (0..6).map(|i| u.find(i)).collect::<Vec<_>>();
        assert_eq!(roots(&mut a), vec![0, 1, 2, 2, 1, 1]);
        assert_eq!(roots(&mut a), roots(&mut b));
        assert!(!a.union(1, 5));
        a.attach(2, 5);
        assert_eq!(a.find(3), 1);
    }
}
