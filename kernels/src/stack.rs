//! The traversal stack both host walks use: fixed-size for the usual depths, growing past them
//! (a BVH can be deeper than any fixed bound on a degenerate scene).

pub(crate) struct Stack<T> {
    fixed: [T; 64],
    len: usize,
    spill: Vec<T>,
}

impl<T: Copy + Default> Stack<T> {
    pub(crate) fn new(first: T) -> Stack<T> {
        let mut s = Stack { fixed: [T::default(); 64], len: 0, spill: Vec::new() };
        s.push(first);
        s
    }

    #[inline]
    pub(crate) fn push(&mut self, v: T) {
        if self.len < 64 {
            self.fixed[self.len] = v;
            self.len += 1;
        } else {
            self.spill.push(v);
        }
    }

    #[inline]
    pub(crate) fn pop(&mut self) -> Option<T> {
        if let Some(v) = self.spill.pop() {
            return Some(v);
        }
        if self.len == 0 {
            return None;
        }
        self.len -= 1;
        Some(self.fixed[self.len])
    }
}
