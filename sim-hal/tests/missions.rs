//! The three missions as `docs/missions.md` defines them: the grid's unreachable cells and their
//! constant, the scores of a swarm that never moves, per-robot shares and the reward detectors.

use pfsm_shared::parse;
use pfsm_shared::trace::MissionKind;
use sim_hal::{run, Mission, RewardDetector, RunConfig, ScoreRule, World};

const STOP: &str = "--nstates 1 --s0 1";
const EXPLORE: &str = "--nstates 1 --s0 0 --rwm0 5";

#[test]
fn the_grid_has_twelve_unreachable_cells_the_corners_and_their_edge_neighbours() {
    let grid = Mission::grid_exploration();
    let mut cells = grid.unreachable_cells();
    cells.sort_unstable();
    let mut expected = Vec::new();
    for (cx, cy) in [(0u8, 0u8), (0, 9), (9, 0), (9, 9)] {
        let step = |c: u8| if c == 0 { 1 } else { c - 1 };
        expected.extend([(cx, cy), (step(cx), cy), (cx, step(cy))]);
    }
    expected.sort_unstable();
    assert_eq!(cells, expected);
    // Each costs 0 + 1 + … + 1199 = 719,400 over 1200 steps, divided by 100.
    assert_eq!(grid.unreachable_cost(), 86_328.0);
    assert!(Mission::foraging().unreachable_cells().is_empty());
    assert_eq!(Mission::aggregation().unreachable_cost(), 0.0);
}

#[test]
fn the_cell_index_is_the_loop_functions_formula() {
    let rule = Mission::grid_exploration().score;
    let at = |x: f32, y: f32| rule.cell_of(sim_hal::Vec2::new(x, y));
    assert_eq!(at(0.0, 0.0), Some((5, 5)));
    assert_eq!(at(-1.2, 1.2), Some((0, 9)));
    assert_eq!(at(-0.01, 0.26), Some((4, 6)));
    assert_eq!(at(1.26, 0.0), None);
    assert_eq!(
        ScoreRule::Aggregation {
            target: sim_hal::Shape::Disc {
                centre: Default::default(),
                radius: 1.0
            }
        }
        .cell_of(Default::default()),
        None
    );
}

/// Cells occupied by the swarm as placed (the world's placement for this seed).
fn occupied_at_placement(mission: &Mission, seed: u64) -> usize {
    let world = World::new(mission.clone(), seed).unwrap();
    let mut cells: Vec<(u8, u8)> = world
        .poses()
        .filter_map(|p| mission.score.cell_of(p.position))
        .collect();
    cells.sort_unstable();
    cells.dedup();
    cells.len()
}

#[test]
fn a_swarm_that_stops_scores_minus_the_unvisited_cells_times_7194() {
    let mission = Mission::grid_exploration();
    let stop = parse(STOP).unwrap();
    for seed in [1, 2, 3, 17] {
        let k = occupied_at_placement(&mission, seed);
        assert!((10..=20).contains(&k), "{k} cells at placement");
        let out = run(&stop, &RunConfig::new(mission.clone()), 0, seed).unwrap();
        assert_eq!(out.score(), -((100 - k) as f64) * 7194.0, "seed {seed}");
        assert!(out.robots.iter().all(|r| r.deliveries == 0));
    }
}

#[test]
fn a_swarm_that_stops_aggregates_only_where_it_was_placed() {
    let mission = Mission::aggregation();
    let ScoreRule::Aggregation { target } = mission.score else {
        panic!("aggregation scores robots on its target");
    };
    let stop = parse(STOP).unwrap();
    let mut total = 0.0;
    for seed in 1..=10 {
        let world = World::new(mission.clone(), seed).unwrap();
        let on: Vec<bool> = world.poses().map(|p| target.contains(p.position)).collect();
        let out = run(&stop, &RunConfig::new(mission.clone()), 0, seed).unwrap();
        let placed = on.iter().filter(|&&b| b).count();
        assert_eq!(out.score(), 1200.0 * placed as f64, "seed {seed}");
        for (r, report) in out.robots.iter().enumerate() {
            assert_eq!(report.deliveries, if on[r] { 1200 } else { 0 });
        }
        total += out.score();
    }
    // ARGoS: 1200 ± 1220 over 30 seeds (one robot on the disc on average).
    assert!((0.0..6000.0).contains(&(total / 10.0)), "{}", total / 10.0);
}

#[test]
fn each_mission_has_its_reward_detector_and_settings() {
    assert_eq!(
        Mission::foraging().reward_detector(),
        RewardDetector::Deliveries
    );
    assert_eq!(
        Mission::aggregation().reward_detector(),
        RewardDetector::BlackFloor
    );
    assert_eq!(
        Mission::grid_exploration().reward_detector(),
        RewardDetector::Terminal
    );
    for kind in MissionKind::ALL {
        let m = Mission::of(kind);
        assert_eq!(m.kind, kind);
        m.validate().unwrap();
        let record = m.record();
        let expected = if kind == MissionKind::Foraging {
            0.7
        } else {
            0.5
        };
        assert_eq!(record.rab_range, expected);
        let light = if kind == MissionKind::GridExploration {
            0.0
        } else {
            5.0
        };
        assert_eq!(record.light_intensity, light);
    }
    let bad = Mission {
        rab_range: 0.9,
        ..Mission::aggregation()
    };
    assert!(bad.validate().is_err());
}

/// Aggregation's per-robot share shows in the trace: the steps a robot's reference model calls
/// the floor black are most of the steps it scored. Fewer, not all: a reading of black plus
/// U(−0.05, 0.05) noise counts black (< 0.03) with probability 0.8, the model wants more than 10
/// of its last 15 readings black, and it needs 5 steps on the disc to fill its window.
#[test]
fn aggregation_rewards_detected_in_the_traces_match_the_worlds_count() {
    let mission = Mission::aggregation();
    let detector = mission.reward_detector();
    let explore = parse(EXPLORE).unwrap();
    let (mut detected, mut earned) = (0.0, 0u64);
    for seed in 0..4 {
        let out = run(&explore, &RunConfig::new(mission.clone()), 0, seed).unwrap();
        let mut steps: Vec<Vec<pfsm_shared::trace::Step>> = vec![Vec::new(); 20];
        pfsm_shared::trace::decode_all(&out.dump(), |r| {
            if let pfsm_shared::trace::Record::Step { robot, step, .. } = r {
                steps[robot as usize].push(step);
            }
        });
        for (r, s) in steps.iter().enumerate() {
            detected += detector.events(s).iter().map(|e| e.1).sum::<f64>();
            earned += out.robots[r].deliveries as u64;
        }
        assert_eq!(
            out.score(),
            out.robots.iter().map(|r| r.deliveries as f64).sum::<f64>()
        );
    }
    assert!(earned > 0);
    let ratio = detected / earned as f64;
    assert!(
        (0.65..1.0).contains(&ratio),
        "detected {detected}, earned {earned}"
    );
}
