//! Treelets: the BVH cut into blocks of at most the configured size, each holding its nodes
//! and the triangles of its leaves, for the stream scheduler to load one at a time.
//!
//! Formation rule (greedy fill, smallest subtree first): a treelet starts at a root node and
//! keeps a frontier of candidate nodes, ordered by the bytes of their whole subtree, smallest
//! first (ties by node number). A candidate whose whole subtree fits in what is left joins
//! with its whole subtree; otherwise, if the node itself (with its leaf triangles) fits, it
//! joins and its inner children become candidates; otherwise it becomes the root of a new
//! treelet. Candidates left when the treelet is full become new roots too, in node order.
//! Taking small subtrees whole avoids the many near-empty treelets a plain breadth-first cut
//! leaves under every full treelet; large subtrees are cut near their tops and fill treelets
//! of their own. Node 0's treelet is treelet 0; every treelet's root is its first node.

use crate::bvh::{Bvh, Child};
use std::collections::VecDeque;

/// Bytes of one node record in memory (see `layout`).
pub const NODE_BYTES: u32 = 64;
/// Bytes of one triangle record in memory.
pub const TRIANGLE_BYTES: u32 = 48;

#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Treelet {
    /// BVH nodes in this treelet, root first.
    pub nodes: Vec<u32>,
    /// Bytes: nodes and the triangles of their leaves.
    pub bytes: u32,
    pub parent: Option<u32>,
    pub children: Vec<u32>,
}

#[derive(Clone, Debug)]
pub struct Treelets {
    pub treelets: Vec<Treelet>,
    /// The treelet of each BVH node.
    pub of_node: Vec<u32>,
    pub capacity: u32,
}

impl Treelets {
    /// Mean fill, in (0, 1].
    pub fn mean_fill(&self) -> f64 {
        let total: f64 = self.treelets.iter().map(|t| f64::from(t.bytes)).sum();
        total / (self.treelets.len() as f64 * f64::from(self.capacity))
    }
}

/// A node's cost: itself and the triangles of its leaf children.
pub fn node_bytes(bvh: &Bvh, n: u32) -> u32 {
    let mut b = NODE_BYTES;
    for c in bvh.nodes[n as usize].child {
        if let Child::Leaf { count, .. } = c {
            b += count * TRIANGLE_BYTES;
        }
    }
    b
}

pub fn form(bvh: &Bvh, capacity: u32) -> Treelets {
    use std::cmp::Reverse;
    use std::collections::BinaryHeap;
    // Bytes of every node's whole subtree (children come after parents in depth-first order).
    let mut subtree = vec![0u64; bvh.nodes.len()];
    for n in (0..bvh.nodes.len()).rev() {
        let mut b = u64::from(node_bytes(bvh, n as u32));
        for c in bvh.nodes[n].child {
            if let Child::Node(k) = c {
                b += subtree[k as usize];
            }
        }
        subtree[n] = b;
    }
    let mut treelets: Vec<Treelet> = Vec::new();
    let mut roots: VecDeque<(u32, Option<u32>)> = VecDeque::from([(0u32, None)]);
    while let Some((root, parent)) = roots.pop_front() {
        let id = treelets.len() as u32;
        let mut t = Treelet { nodes: Vec::new(), bytes: 0, parent, children: Vec::new() };
        let mut frontier = BinaryHeap::from([Reverse((subtree[root as usize], root))]);
        let mut cut: Vec<u32> = Vec::new();
        while let Some(Reverse((size, n))) = frontier.pop() {
            let left = u64::from(capacity - t.bytes.min(capacity));
            if size <= left {
                // The whole subtree joins, in depth-first order.
                let mut stack = vec![n];
                while let Some(m) = stack.pop() {
                    t.bytes += node_bytes(bvh, m);
                    t.nodes.push(m);
                    for c in bvh.nodes[m as usize].child.iter().rev() {
                        if let Child::Node(k) = *c {
                            stack.push(k);
                        }
                    }
                }
                continue;
            }
            let cost = node_bytes(bvh, n);
            // A treelet's root always goes in, however large (a leaf is at most 16 triangles).
            if t.nodes.is_empty() || u64::from(cost) <= left {
                t.bytes += cost;
                t.nodes.push(n);
                for c in bvh.nodes[n as usize].child {
                    if let Child::Node(k) = c {
                        frontier.push(Reverse((subtree[k as usize], k)));
                    }
                }
            } else {
                cut.push(n);
            }
        }
        cut.sort_unstable();
        for n in cut {
            roots.push_back((n, Some(id)));
        }
        if let Some(p) = parent {
            treelets[p as usize].children.push(id);
        }
        treelets.push(t);
    }
    let mut of_node = vec![u32::MAX; bvh.nodes.len()];
    for (i, t) in treelets.iter().enumerate() {
        for &n in &t.nodes {
            of_node[n as usize] = i as u32;
        }
    }
    Treelets { treelets, of_node, capacity }
}
