use pfsm_host::estimate::{model::Resolution, Evidence, Modification, Target};
fn main() {
    let dir = std::env::args().nth(1).unwrap();
    let r: u8 = std::env::args().nth(2).unwrap().parse().unwrap();
    let files = pfsm_host::dump::expand(&[dir.into()]).unwrap();
    let data = pfsm_host::episode::load(&files).unwrap();
    let ev = Evidence::new(&data);
    let det: f64 = ev.rewards.runs.iter().map(|r| r.events).sum::<f64>() / ev.episodes.len() as f64;
    println!(
        "detected events/robot {det:.3}, rate {:?}",
        ev.rewards.detection_rate()
    );
    let t = if r == 255 {
        Target::identity(&data.machine)
    } else {
        Target::new(
            &data.machine,
            &Modification::RemoveState {
                state: r,
                settings: vec![],
            },
        )
        .unwrap()
    };
    let res = Resolution::for_machines(&data.machine, &t.machine);
    let all: Vec<usize> = (0..ev.decisions.runs).collect();
    let m = ev.observations.fit(&all, res);
    if std::env::var("CHAIN").is_ok() {
        for ((o, c), row) in m.chain(0) {
            let row: Vec<String> = row.iter().map(|(o2, p)| format!("{o2}:{p:.4}")).collect();
            println!("s0 o{o} age{} k{}: {}", c / 2, c % 2, row.join(" "));
        }
    }
    for (name, tg) in [
        ("behaviour", Target::identity(&data.machine)),
        ("target", t),
    ] {
        let plan =
            pfsm_host::estimate::model::Plan::new(&tg, &m, &ev.observations.executed).unwrap();
        let v = m.values(&plan, ev.decisions.horizon, false);
        let mut s = 0.0;
        for e in &ev.decisions.episodes {
            let st = ev.decisions.steps[e.start];
            s += v.last[plan.index(
                0,
                true,
                res.index(st.observation),
                plan.context(st.age, st.memory),
            )];
        }
        println!(
            "{name}: model events/robot {:.3}",
            s / ev.episodes.len() as f64
        );
    }
}
#[allow(dead_code)]
fn unused() {}
