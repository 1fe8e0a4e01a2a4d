//! The packed R-tree against brute force: every query reports exactly the boxes that pass its
//! test, nearest-first order is the sorted order of the distances, a traversal of one's own
//! reaches every item once, and a tree rebuilt from its order is the same tree.

use proptest::prelude::*;
use viaplan_geom::{Box2, PackedTree, TreeChild};

/// Boxes on a coarse lattice (many equal and touching boxes, degenerate points and segments),
/// some empty (minimum above maximum).
fn boxes() -> impl Strategy<Value = Vec<Box2>> {
    prop::collection::vec((0i32..40, 0i32..40, 0i32..6, 0i32..6, 0u8..20), 0..400).prop_map(|v| {
        v.into_iter()
            .map(|(x, y, w, h, kind)| {
                let (x, y, w, h) = (f64::from(x), f64::from(y), f64::from(w), f64::from(h));
                if kind == 0 {
                    [f64::INFINITY, f64::INFINITY, f64::NEG_INFINITY, f64::NEG_INFINITY]
                } else {
                    [x, y, x + w, y + h]
                }
            })
            .collect()
    })
}

fn meets(a: &Box2, b: &Box2) -> bool {
    a[0] <= b[2] && b[0] <= a[2] && a[1] <= b[3] && b[1] <= a[3]
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    #[test]
    fn intersecting_equals_brute_force(bs in boxes(), q in (0i32..45, 0i32..45, 0i32..12, 0i32..12)) {
        let tree = PackedTree::new(&bs);
        let q = [f64::from(q.0), f64::from(q.1), f64::from(q.0 + q.2), f64::from(q.1 + q.3)];
        let got: Vec<u32> = tree.intersecting(q).collect();
        // In packed order (depth first, children in order), each once.
        let packed: Vec<u32> = tree.order().iter().copied().filter(|&i| meets(&bs[i as usize], &q)).collect();
        prop_assert_eq!(&got, &packed);
        let mut got = got;
        got.sort_unstable();
        let want: Vec<u32> = (0..bs.len() as u32).filter(|&i| meets(&bs[i as usize], &q)).collect();
        prop_assert_eq!(got, want);
    }

    #[test]
    fn nearest_is_sorted_by_distance(bs in boxes(), p in (-5i32..45, -5i32..45)) {
        let tree = PackedTree::new(&bs);
        let p = [f64::from(p.0) + 0.5, f64::from(p.1) + 0.25];
        let d2 = |i: u32| PackedTree::box_distance_2(&bs[i as usize], p);
        let got: Vec<(u32, f64)> = tree.nearest(p, d2).collect();
        // Every item once, in order of distance.
        let mut ids: Vec<u32> = got.iter().map(|g| g.0).collect();
        ids.sort_unstable();
        prop_assert_eq!(ids, (0..bs.len() as u32).collect::<Vec<_>>());
        prop_assert!(got.windows(2).all(|w| w[0].1 <= w[1].1), "out of order: {:?}", got);
        prop_assert!(got.iter().all(|&(i, d)| d == d2(i)));
        // The same order on a second run.
        prop_assert_eq!(tree.nearest(p, d2).collect::<Vec<_>>(), got);
    }

    #[test]
    fn traversal_reaches_every_item_inside_its_nodes(bs in boxes()) {
        let tree = PackedTree::new(&bs);
        let mut seen = vec![0u32; bs.len()];
        let mut stack: Vec<_> = tree.root().into_iter().collect();
        while let Some(n) = stack.pop() {
            let nb = *tree.node_box(n);
            for (c, b) in tree.children(n) {
                // A child's box lies inside its node's (empty boxes lie nowhere and need not).
                if b[0] <= b[2] {
                    prop_assert!(nb[0] <= b[0] && nb[1] <= b[1] && b[2] <= nb[2] && b[3] <= nb[3]);
                }
                match c {
                    TreeChild::Item(i) => {
                        prop_assert_eq!(b, &bs[i as usize]);
                        seen[i as usize] += 1;
                    }
                    TreeChild::Node(m) => stack.push(m),
                }
            }
        }
        prop_assert!(seen.iter().all(|&s| s == 1));
        prop_assert_eq!(tree.len(), bs.len());
    }

    #[test]
    fn rebuilt_from_its_order_is_the_same_tree(bs in boxes(), swap in any::<prop::sample::Index>()) {
        let tree = PackedTree::new(&bs);
        let again = PackedTree::from_order(&bs, tree.order().to_vec());
        prop_assert_eq!(again, Ok(tree.clone()));
        if !bs.is_empty() {
            // Not a permutation: refused, never a tree that misses items.
            let mut bad = tree.order().to_vec();
            let k = swap.index(bad.len());
            bad[k] = bad[(k + 1) % bad.len()];
            prop_assert_eq!(bad.len() == 1, PackedTree::from_order(&bs, bad).is_ok());
            prop_assert!(PackedTree::from_order(&bs, tree.order()[1..].to_vec()).is_err());
        }
    }
}
