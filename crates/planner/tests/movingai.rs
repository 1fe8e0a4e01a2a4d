//! Correct lengths on real benchmark maps: the Moving AI any-angle optima published with
//! Polyanya (see `fixtures/movingai/README.md`).

use std::path::Path;
use viaplan_map::{Map, import_movingai};
use viaplan_planner::{ObstacleOptions, ObstaclePlanner, Planner, Status, Visibility};

fn fixture(name: &str) -> String {
    format!("{}/../../fixtures/movingai/{name}", env!("CARGO_MANIFEST_DIR"))
}

fn expected(name: &str) -> Vec<f64> {
    let text = std::fs::read_to_string(fixture(name)).expect("expected lengths");
    text.lines()
        .filter(|l| !l.starts_with('#') && !l.trim().is_empty())
        .map(|l| l.split('\t').nth(9).expect("column 10").parse().expect("a number"))
        .collect()
}

/// The expected lengths are printed to (at least) 6 significant digits: a correct length lies
/// within half a unit of the 6th significant digit of the printed value.
fn matches(got: f64, printed: f64) -> bool {
    if printed == 0.0 {
        return got == 0.0;
    }
    let unit = 10f64.powi(printed.abs().log10().floor() as i32 - 5);
    (got - printed).abs() <= 0.5 * unit * (1.0 + 1e-9)
}

fn check(map: &Map, want: &[f64], every: usize, visibility: Visibility) {
    let p = ObstaclePlanner::new(map, &ObstacleOptions { visibility, ..Default::default() }).expect("prepare");
    check_with(&p, map, want, every);
}

fn check_with(p: &ObstaclePlanner, map: &Map, want: &[f64], every: usize) {
    let picked: Vec<usize> = (0..map.queries.len()).step_by(every).collect();
    let queries: Vec<_> = picked.iter().map(|&i| map.queries[i]).collect();
    let results = p.plan_all(&queries);
    let mut bad = Vec::new();
    for (&i, r) in picked.iter().zip(&results) {
        match (r.status, r.length) {
            (Status::Ok, Some(l)) if matches(l, want[i]) => {}
            _ => bad.push((i, want[i], r.status, r.length)),
        }
    }
    assert!(bad.is_empty(), "{} of {} wrong, first: {:?}", bad.len(), picked.len(), &bad[..bad.len().min(5)]);
}

#[test]
fn arena_all_160_pairs() {
    let map = import_movingai(fixture("arena.map"), Some(Path::new(&fixture("arena.scen")))).expect("arena");
    let want = expected("arena_expected.tsv");
    assert_eq!(map.queries.len(), 160);
    check(&map, &want, 1, Visibility::Precomputed);
    check(&map, &want, 1, Visibility::OnDemand);
}

#[test]
fn aurora_sample() {
    let map = import_movingai(fixture("aurora.map"), Some(Path::new(&fixture("aurora.scen")))).expect("aurora");
    let want = expected("aurora_expected.tsv");
    assert_eq!(map.queries.len(), 2990);
    // Every 23rd pair: 130 pairs over all buckets.
    check(&map, &want, 23, Visibility::Precomputed);
}

/// All 2,990 pairs (3 s in release since visibility comes from the triangulation; it was a
/// minute before, and ignored).
#[test]
fn aurora_all_2990_pairs() {
    let map = import_movingai(fixture("aurora.map"), Some(Path::new(&fixture("aurora.scen")))).expect("aurora");
    check(&map, &expected("aurora_expected.tsv"), 1, Visibility::Precomputed);
}

/// The index (hub labels of aurora's visibility graph): all 2,990 pairs to the published
/// lengths, and every 7th equal to the search's answer.
#[test]
fn aurora_all_2990_pairs_with_the_index() {
    let map = import_movingai(fixture("aurora.map"), Some(Path::new(&fixture("aurora.scen")))).expect("aurora");
    let options = ObstacleOptions { visibility: Visibility::Precomputed, index: true, ..Default::default() };
    let p = ObstaclePlanner::new(&map, &options).expect("prepare");
    assert!(p.index_bytes().is_some_and(|b| b > 0));
    check_with(&p, &map, &expected("aurora_expected.tsv"), 1);
    let plain = viaplaner(&map);
    let sample: Vec<_> = map.queries.iter().step_by(7).copied().collect();
    for (q, (a, b)) in sample.iter().zip(plain.plan_all(&sample).iter().zip(p.plan_all(&sample))) {
        let (x, y) = (a.length.expect("search"), b.length.expect("index"));
        assert!((x - y).abs() <= 1e-9 * x.max(1.0), "{q:?}: search {x}, index {y}");
    }
}

#[test]
#[allow(clippy::approx_constant, reason = "1.41421 is the printed reference value, not an approximation of sqrt 2")]
fn the_six_digit_rule() {
    assert!(matches(std::f64::consts::SQRT_2, 1.41421));
    assert!(matches(1025.5849770356613, 1025.585));
    assert!(!matches(1025.6, 1025.585));
    assert!(!matches(1.41431, 1.41421));
}

/// A 30 x 30 distance matrix on aurora (one search per source) against the single plans.
#[test]
fn aurora_matrix_equals_single_plans() {
    let map = import_movingai(fixture("aurora.map"), Some(Path::new(&fixture("aurora.scen")))).expect("aurora");
    let p = viaplaner(&map);
    let pts: Vec<geo::Coord<f64>> = map.queries.iter().step_by(97).flat_map(|q| [q.start, q.goal]).take(30).collect();
    let m = p.matrix(&pts, &pts);
    for (i, s) in pts.iter().enumerate() {
        for (j, g) in pts.iter().enumerate().step_by(3) {
            let one = p.plan(&viaplan_map::Query::new([s.x, s.y], [g.x, g.y])).length;
            let got = m[i][j].map(|x| x.0);
            match (got, one) {
                (Some(a), Some(b)) => {
                    assert!((a - b).abs() <= 1e-9 * b.max(1.0), "{s:?} -> {g:?}: matrix {a} plan {b}")
                }
                (a, b) => assert_eq!(a, b, "{s:?} -> {g:?}"),
            }
        }
    }
}

fn viaplaner(map: &Map) -> ObstaclePlanner {
    let options = ObstacleOptions { visibility: Visibility::Precomputed, ..Default::default() };
    ObstaclePlanner::new(map, &options).expect("prepare")
}
