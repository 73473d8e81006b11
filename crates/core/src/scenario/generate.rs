//! A scenario for one junction of any SUMO network (`cosim scenario new`, and `cosim run --net`
//! on a network no scenario uses): which junction, the ego's route through it, its start, goal
//! and time limit, the observation's ranges and the demand, by the rules of
//! docs/scenarios.md's "Your own junction". The shipped scenarios are the models: a junction
//! gets the intersection's actions, rewards and episode rules, a roundabout the roundabout's.

use std::collections::{BTreeMap, BTreeSet};
use std::fmt::Write as _;
use std::path::{Component, Path, PathBuf};

use super::{Actions, Ego, Episode, LoadedScenario, Scenario, SumoFiles, Traffic};
use crate::atomic_file::{WriteError, write_atomically};
use crate::config::ConfigError;
use crate::sumo::net::{Edge, Net, NetError, Point};
use crate::sumo::xml::{self, XmlError};

/// How far before the junction the ego starts, along its lane, metres (the study's 40 m).
pub const START_BEFORE_M: f64 = 40.0;
/// How far into the exit the goal is: at a junction, and at a roundabout (the study's).
pub const GOAL_INTO_EXIT_M: f64 = 25.0;
pub const ROUNDABOUT_GOAL_INTO_EXIT_M: f64 = 10.0;
/// Seconds added to the free-road time at the middle target speed: the study's roundabout
/// gives 13 s for a path its ego drives in 10.6 s at IDLE.
pub const TIME_MARGIN_S: f64 = 2.5;
/// Insertions per second on every arm of the generated demand: busy, with queues short enough
/// for SUMO's ordinary drivers at a right-before-left junction (at 0.1 they grow there). The
/// shipped intersection has 0.15, with drivers bolder than these.
pub const ARM_FLOW_PER_S: f64 = 0.06;
/// ... and at most this many in all, shared by the arms (a junction of six arms gets 0.04 each:
/// at 0.06 SUMO's own driver waits out its time limit in two episodes of three there).
pub const JUNCTION_FLOW_PER_S: f64 = 0.24;

/// The generated demand on each of `arms` arms, insertions per second.
pub fn arm_flow_per_s(arms: usize) -> f64 {
    let shared = (JUNCTION_FLOW_PER_S / arms.max(1) as f64 * 1000.0).floor() / 1000.0;
    ARM_FLOW_PER_S.min(shared)
}
/// The shipped scenarios, the models of made ones: their rewards, episode rules, observation,
/// challenger and least warm-up, and their action sets (the roundabout's, with lane changes,
/// where the ego's route has two lanes).
const INTERSECTION: &str = include_str!("../../../../scenarios/intersection.toml");
const ROUNDABOUT: &str = include_str!("../../../../scenarios/roundabout.toml");

/// The controlled vehicle of the shipped scenarios, written beside a generated one.
const EGO_TYPES: &str = include_str!("../../../../sumo_nets/ego.add.xml");

fn model(text: &str) -> Scenario {
    toml::from_str(text).expect("the shipped scenario files parse (tests load them)")
}

#[derive(Debug, thiserror::Error)]
pub enum GenerateError {
    #[error(transparent)]
    Net(#[from] NetError),
    #[error(transparent)]
    Xml(#[from] XmlError),
    #[error(transparent)]
    Write(#[from] WriteError),
    #[error(transparent)]
    Config(#[from] Box<ConfigError>),
    #[error("{}: {message}", net.display())]
    Refused { net: PathBuf, message: String },
    #[error("{} already exists: pass another --out, or remove it first", path.display())]
    Exists { path: PathBuf },
}

/// Which way the ego turns at the junction.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Turn {
    Left,
    Straight,
    Right,
}

/// What to build a scenario from: a network and, optionally, the choices the rules would make.
#[derive(Debug, Clone, Default)]
pub struct Request {
    pub net: PathBuf,
    pub junction: Option<String>,
    pub route: Option<Vec<String>>,
    /// Default: left at a junction, the second exit at a roundabout.
    pub turn: Option<Turn>,
    /// The network's own demand; empty: random flows on every arm.
    pub routes: Vec<PathBuf>,
}

/// A scenario made by the rules, with what was chosen and why, ready to write.
#[derive(Debug, Clone)]
pub struct Generated {
    pub scenario: Scenario,
    /// The lines `cosim scenario new` prints: each choice and its reason.
    pub choices: Vec<String>,
    /// The generated demand (a `.rou.xml`), unless the network's own was given.
    demand: Option<String>,
    /// The traffic's vehicle types (a `.add.xml`), unless the network's own demand defines them.
    vtypes: Option<String>,
    /// The longest the ego's light stays red, seconds (0 without one).
    red_s: f64,
    /// The arms cosim's demand has flows on (0 with the network's own demand).
    pub arms: usize,
}

/// The junction a scenario is built around: one node, or a roundabout's ring of nodes.
#[derive(Debug, Clone)]
struct Site {
    id: String,
    nodes: BTreeSet<String>,
    /// Ring edges (empty for one node).
    ring: BTreeSet<String>,
    centre: Point,
    roundabout: bool,
}

/// A way through the site: the edges from an entry to an exit, and the kind of turn.
#[derive(Debug, Clone)]
struct Through {
    edges: Vec<String>,
    turn: Option<Turn>,
    /// Metres along the ring before the exit (0 at a plain junction).
    ring_m: f64,
}

/// Builds a scenario for `request` by the rules (nothing is written yet).
pub fn generate(request: &Request) -> Result<Generated, GenerateError> {
    let net = Net::load(&request.net)?;
    let refuse = |message: String| GenerateError::Refused { net: net.path.clone(), message };
    let mut choices = Vec::new();
    let site = choose_site(&net, request, &mut choices).map_err(refuse)?;
    let entries = entries(&net, &site);
    let route = route_through(&net, &site, &entries, request, &mut choices).map_err(refuse)?;
    let ends = Ends::of(&net, &site, &route, &mut choices).map_err(refuse)?;
    let way = Way { net: &net, site: &site, entries: &entries, route: &route, ends };
    let own = match request.routes.as_slice() {
        [] => OwnDemand { earliest_s: 0.0, vtypes: Vec::new() },
        files => demand_near(&net, &site, &entries, files).map_err(refuse)?,
    };
    // The network's own files may define the ids of cosim's drivers: theirs then stand.
    let clash = own.vtypes.iter().any(|t| TRAFFIC_TYPE_IDS.contains(&t.as_str()));
    let scenario = way.scenario(request, &own, clash);
    let demand = request.routes.is_empty().then(|| flows(&net, &site, &entries));
    let red_s = net.longest_red_s(&route[0], &route[1]).unwrap_or(0.0);
    choices.extend(traffic_choices(request, &scenario, &entries, own.earliest_s, red_s, clash));
    let vtypes = (!clash).then(traffic_types);
    let arms = if demand.is_some() { entries.len() } else { 0 };
    Ok(Generated { scenario, choices, demand, vtypes, red_s, arms })
}

/// The junction: `--junction`, else where `--route`'s first edge ends, else the network's
/// roundabout or its busiest junction; notes the choice and why.
fn choose_site(net: &Net, request: &Request, choices: &mut Vec<String>) -> Result<Site, String> {
    if let Some(route) = &request.route {
        check_route(net, route)?;
    }
    let route_start = request.route.as_ref().and_then(|r| net.edge(&r[0])?.to.clone());
    let site = match (&request.junction, &route_start) {
        (Some(id), _) | (None, Some(id)) => site_named(net, id)?,
        (None, None) => busiest_site(net)?,
    };
    let named = if site.roundabout {
        let nodes = site.nodes.iter().cloned().collect::<Vec<_>>().join(", ");
        format!("{} (nodes {nodes})", site.id)
    } else {
        site.id.clone()
    };
    let why = match (&request.junction, &route_start) {
        (Some(_), _) => "given by --junction".to_owned(),
        (None, Some(_)) => "where --route's first edge ends".to_owned(),
        (None, None) if site.roundabout => "the network's roundabout".to_owned(),
        (None, None) => format!(
            "the one with the most incoming lanes ({}) among those with three or more arms",
            incoming_lanes(net, &site)
        ),
    };
    let (x, y) = site.centre;
    choices.push(format!("junction   {named} at ({x:.1}, {y:.1}): {why}"));
    Ok(site)
}

/// The ego's route: `--route` (checked to go through the site), else the rules' choice.
fn route_through(
    net: &Net,
    site: &Site,
    entries: &[&Edge],
    request: &Request,
    choices: &mut Vec<String>,
) -> Result<Vec<String>, String> {
    let Some(route) = &request.route else {
        let (route, why) = choose_route(net, site, entries, request.turn)?;
        choices.push(format!("route      {}: {why}", route.join(" → ")));
        return Ok(route);
    };
    let exits = exits(net, site);
    let enters = entries.iter().any(|e| e.id == route[0]);
    let leaves = route.iter().skip(1).any(|e| exits.contains(&e.as_str()));
    if !enters || !leaves {
        return Err(format!(
            "--route {} does not go through junction {}: it must start on an edge entering it \
             ({}) and leave it",
            route.join(","),
            site.id,
            entries.iter().map(|e| e.id.as_str()).collect::<Vec<_>>().join(", ")
        ));
    }
    choices.push(format!("route      {}: given by --route", route.join(" → ")));
    Ok(route.clone())
}

/// Where the ego starts and where its goal is, and the approach's speed limit.
struct Ends {
    start_distance_m: f64,
    goal_edge: String,
    goal_distance_m: f64,
    /// The speed limit of the start lane, m/s.
    limit_mps: f64,
}

impl Ends {
    /// About 40 m before the stop line on the route's first lane (the scenario's start lane),
    /// and the study's distance into the exit; shortened where an arm is shorter.
    fn of(
        net: &Net,
        site: &Site,
        route: &[String],
        choices: &mut Vec<String>,
    ) -> Result<Ends, String> {
        let approach = net.edge(&route[0]).expect("checked: an edge of the net");
        let lane = approach.lanes.first().ok_or_else(|| format!("{} has no lane", approach.id))?;
        let before = shortened(START_BEFORE_M, lane.length, 5.0);
        let start_distance_m = round2(distance(lane.point_at(lane.length - before), site.centre));
        choices.push(if before < START_BEFORE_M {
            format!(
                "start      {before:.1} m before the junction on {} (its arm is {:.1} m long, \
                 shorter than {START_BEFORE_M} m + 5 m), {start_distance_m} m from the centre",
                approach.id, lane.length
            )
        } else {
            format!(
                "start      {before:.0} m before the junction on {}, {start_distance_m} m from \
                 the centre",
                approach.id
            )
        });
        let goal_edge = route.last().expect("a route has edges").clone();
        let exit = net.edge(&goal_edge).expect("checked: an edge of the net");
        let exit_len = exit.lanes.iter().map(|l| l.length).fold(f64::INFINITY, f64::min);
        let wanted = if site.roundabout { ROUNDABOUT_GOAL_INTO_EXIT_M } else { GOAL_INTO_EXIT_M };
        let goal_distance_m = round2(shortened(wanted, exit_len, 1.0));
        let shorter = if goal_distance_m < wanted {
            format!(" (the exit is {exit_len:.1} m long, shorter than {wanted} m + 1 m)")
        } else {
            String::new()
        };
        choices.push(format!("goal       {goal_distance_m} m into {goal_edge}{shorter}"));
        Ok(Ends { start_distance_m, goal_edge, goal_distance_m, limit_mps: lane.speed })
    }
}

/// What the rules chose: the junction, its entries, the ego's route and its ends.
struct Way<'a> {
    net: &'a Net,
    site: &'a Site,
    entries: &'a [&'a Edge],
    route: &'a [String],
    ends: Ends,
}

impl Way<'_> {
    /// The scenario itself: the shipped model's rules with this way's route, ends, speeds,
    /// warm-up, challenger and observation ranges.
    fn scenario(&self, request: &Request, own: &OwnDemand, clash: bool) -> Scenario {
        let Way { net, site, entries, route, ref ends } = *self;
        // Speeds from the approach's limit: the top target 0.9 of it (to 0.5 m/s), the middle half.
        let top = ((0.9 * ends.limit_mps * 2.0).floor() / 2.0).max(1.0);
        let route_edges = || route.iter().filter_map(|e| net.edge(e));
        let route_limit = route_edges()
            .flat_map(|e| e.lanes.iter().map(|l| l.speed))
            .fold(ends.limit_mps, f64::max);
        let multi_lane = route_edges().any(|e| e.lanes.len() > 1);
        let busy_s = entries
            .iter()
            .map(|e| e.lanes.first().map_or(0.0, |l| l.length / l.speed.max(1.0)))
            .fold(0.0, f64::max)
            + 10.0;
        let challenger_vtype = if clash {
            own.vtypes.iter().find(|t| *t == "car").unwrap_or(&own.vtypes[0]).clone()
        } else {
            "car".to_owned()
        };
        let (junction_model, roundabout_model) = (model(INTERSECTION), model(ROUNDABOUT));
        let model = if site.roundabout { &roundabout_model } else { &junction_model };
        let observation = &model.observation;
        Scenario {
            name: scenario_name(&net.path, &site.id),
            sumo: SumoFiles {
                net: net.path.clone(),
                junction_centre_m: [site.centre.0, site.centre.1],
                routes: request.routes.clone(),
                additional: Vec::new(),
                step_length_s: 0.1,
                extra_args: Vec::new(),
            },
            traffic: Traffic {
                density: 1.0,
                anomalous_share: 0.0,
                warmup_s: (own.earliest_s + busy_s).max(model.traffic.warmup_s).ceil(),
                warmup_jitter_s: net.cycle_s(&route[0], &route[1]).unwrap_or(0.0),
                challenger: model.traffic.challenger && !net.crossing_entries(&route[0]).is_empty(),
                challenger_probability: model.traffic.challenger_probability,
                challenger_speed_mps: model.traffic.challenger_speed_mps.min(top),
                challenger_vtype,
                start: model.traffic.start,
                pool_size: model.traffic.pool_size,
                pool_seed: model.traffic.pool_seed,
            },
            ego: Ego {
                vtype: "ego".into(),
                route: route.to_vec(),
                start_distance_m: ends.start_distance_m,
                start_speed_mps: top / 2.0,
                goal_edge: ends.goal_edge.clone(),
                goal_distance_m: ends.goal_distance_m,
                obey_signals: true,
            },
            // The time limit is set once the path is measured (`Generated::write`).
            episode: Episode { time_limit_s: 1.0, ..model.episode.clone() },
            actions: Actions {
                set: if multi_lane { &roundabout_model } else { &junction_model }
                    .actions
                    .set
                    .clone(),
                target_speeds_mps: vec![0.0, top / 2.0, top],
            },
            reward: model.reward.clone(),
            observation: super::ObservationSpec {
                position_range_m: ((2.0 * ends.start_distance_m / 10.0).ceil() * 10.0)
                    .max(observation.position_range_m),
                velocity_range_mps: ((route_limit / 5.0).ceil() * 5.0)
                    .max(observation.velocity_range_mps),
                ..observation.clone()
            },
            safety: model.safety.clone(),
        }
    }
}

/// The lines on the demand, the ego's signal and the drivers' types.
fn traffic_choices(
    request: &Request,
    scenario: &Scenario,
    entries: &[&Edge],
    demand_start_s: f64,
    red_s: f64,
    clash: bool,
) -> Vec<String> {
    let warmup_s = scenario.traffic.warmup_s;
    let mut choices = vec![if request.routes.is_empty() {
        format!(
            "demand     random flows of {} veh/s on each of the {} arms, each vehicle to a \
             random exit; warm-up {warmup_s} s",
            arm_flow_per_s(entries.len()),
            entries.len()
        )
    } else {
        format!(
            "demand     {} (first departure at {demand_start_s} s); warm-up {warmup_s} s",
            request.routes.iter().map(|p| p.display().to_string()).collect::<Vec<_>>().join(", ")
        )
    }];
    if red_s > 0.0 {
        choices.push(format!(
            "signals    the ego obeys red (ego.obey_signals); its light can stay red {red_s} s, \
             added to the time limit; warm-ups vary over its {} s cycle (traffic.warmup_jitter_s)",
            scenario.traffic.warmup_jitter_s
        ));
    }
    if clash {
        choices.push(format!(
            "drivers    the demand files define vType ids cosim's traffic uses ({}): their types \
             stand and cosim's are left out (traffic.anomalous_share then needs their own \
             \"traffic\" distribution); the challenger is a {:?}",
            TRAFFIC_TYPE_IDS.join(", "),
            scenario.traffic.challenger_vtype
        ));
    }
    choices
}

impl Generated {
    /// Writes the scenario to `out` (a `.toml`), with its demand and vehicle types beside it
    /// (`<stem>.rou.xml`, `<stem>.vtypes.add.xml`, `<stem>.ego.add.xml`), the time limit set
    /// from the measured path, and validates it. Refuses to replace an existing scenario.
    pub fn write(mut self, out: &Path) -> Result<(LoadedScenario, Vec<String>), GenerateError> {
        if out.exists() {
            return Err(GenerateError::Exists { path: out.to_owned() });
        }
        let dir = out.parent().filter(|d| !d.as_os_str().is_empty()).unwrap_or(Path::new("."));
        std::fs::create_dir_all(dir).map_err(|source| WriteError {
            path: dir.to_owned(),
            step: "cannot create the folder".into(),
            source,
        })?;
        let stem = out.file_stem().and_then(|s| s.to_str()).unwrap_or("scenario").to_owned();
        let write_text = |name: String, text: &str| -> Result<PathBuf, WriteError> {
            let path = dir.join(name);
            write_atomically(&path, |w| w.write_all(text.as_bytes()))?;
            Ok(path)
        };
        let files = &mut self.scenario.sumo;
        files.additional = Vec::new();
        if let Some(vtypes) = &self.vtypes {
            files.additional.push(write_text(format!("{stem}.vtypes.add.xml"), vtypes)?);
        }
        files.additional.push(write_text(format!("{stem}.ego.add.xml"), EGO_TYPES)?);
        if let Some(demand) = &self.demand {
            files.routes = vec![write_text(format!("{stem}.rou.xml"), demand)?];
        }
        let red_s = self.red_s;
        // Two passes: the path's length (and so the time limit) comes from the loaded scenario.
        let provisional = self.write_scenario(out, dir)?;
        let middle = provisional.scenario.actions.target_speeds_mps[1];
        let free_s = provisional.free_road_time_s(middle).expect("the middle target is above 0");
        let period = self.scenario.episode.decision_period_s;
        self.scenario.episode.time_limit_s =
            ((free_s + TIME_MARGIN_S + red_s) / period).ceil() * period;
        self.choices.push(format!(
            "time limit {} s: {free_s:.1} s on a free road at the middle target {middle} m/s, \
             + {TIME_MARGIN_S} s{}",
            self.scenario.episode.time_limit_s,
            if red_s > 0.0 { format!(" + {red_s} s of red") } else { String::new() }
        ));
        // The provisional file (a regular file this call wrote) is replaced whole.
        let loaded = self.write_scenario(out, dir)?;
        Ok((loaded, self.choices))
    }

    fn write_scenario(&self, out: &Path, dir: &Path) -> Result<LoadedScenario, GenerateError> {
        let mut s = self.scenario.clone();
        let relative = |p: &Path| relative_to(dir, p);
        s.sumo.net = relative(&s.sumo.net);
        s.sumo.routes = s.sumo.routes.iter().map(|p| relative(p)).collect();
        s.sumo.additional = s.sumo.additional.iter().map(|p| relative(p)).collect();
        let mut text = String::from(
            "# Made by `cosim scenario new` by the rules of docs/scenarios.md (\"Your own junction\"):\n",
        );
        for line in &self.choices {
            let _ = writeln!(text, "#   {line}");
        }
        text.push_str("# Paths are relative to this file. Edit freely, then `cosim check` it.\n\n");
        text.push_str(&toml::to_string(&s).expect("a scenario serialises"));
        write_atomically(out, |w| w.write_all(text.as_bytes()))?;
        Scenario::load(out, &[]).map_err(|e| GenerateError::Config(Box::new(e)))
    }
}

/// A scenario's name: the network's file name without `.net.xml`, and the junction.
fn scenario_name(net: &Path, junction: &str) -> String {
    let file = net.file_name().and_then(|f| f.to_str()).unwrap_or("net");
    let stem = file.trim_end_matches(".gz").trim_end_matches(".xml").trim_end_matches(".net");
    format!("{stem}-{junction}").replace(['/', ' ', '#', ':'], "_")
}

/// `wanted` metres along a lane of `length` metres, leaving `spare` metres free; less where
/// the lane is too short (never less than half of it).
fn shortened(wanted: f64, length: f64, spare: f64) -> f64 {
    if length >= wanted + spare { wanted } else { (length - spare).max(length / 2.0) }
}

fn round2(v: f64) -> f64 {
    (v * 100.0).round() / 100.0
}

fn distance(a: Point, b: Point) -> f64 {
    ((a.0 - b.0).powi(2) + (a.1 - b.1).powi(2)).sqrt()
}

/// `path` relative to the folder `dir` (both made absolute), or absolute where they share no root.
fn relative_to(dir: &Path, path: &Path) -> PathBuf {
    let (Ok(dir), Ok(path)) = (std::fs::canonicalize(dir), std::fs::canonicalize(path)) else {
        return path.to_owned();
    };
    let (d, p): (Vec<Component>, Vec<Component>) =
        (dir.components().collect(), path.components().collect());
    let common = d.iter().zip(&p).take_while(|(a, b)| a == b).count();
    if common == 0 {
        return path;
    }
    let mut out: PathBuf = d[common..].iter().map(|_| Component::ParentDir).collect();
    out.extend(&p[common..]);
    out
}

/// Every edge of the route is in the net and leads to the next.
fn check_route(net: &Net, route: &[String]) -> Result<(), String> {
    if route.len() < 2 {
        return Err(format!(
            "--route {} needs at least two edges: one entering the junction, one leaving it",
            route.join(",")
        ));
    }
    if let Some(missing) = route.iter().find(|e| net.edge(e).is_none()) {
        return Err(format!(
            "--route: edge {missing:?} is not in the network; its edges include {}",
            some_of(net.normal_edge_ids())
        ));
    }
    if let Some(pair) = route.windows(2).find(|p| !net.connected(&p[0], &p[1])) {
        let next: Vec<&str> = net
            .connections
            .iter()
            .filter(|(from, _)| *from == pair[0])
            .map(|(_, to)| to.as_str())
            .collect();
        return Err(format!(
            "--route: edge {:?} does not lead to {:?}; from {:?} the network goes on to {}",
            pair[0],
            pair[1],
            pair[0],
            if next.is_empty() { "nothing".to_owned() } else { next.join(", ") }
        ));
    }
    Ok(())
}

/// Up to 20 of `ids`, with how many more there are.
fn some_of<'a>(ids: impl Iterator<Item = &'a str>) -> String {
    let ids: Vec<&str> = ids.collect();
    let shown = ids.iter().take(20).copied().collect::<Vec<_>>().join(", ");
    if ids.len() > 20 { format!("{shown} and {} more", ids.len() - 20) } else { shown }
}

/// The junctions that neighbour `node` through normal edges (its arms).
fn arms(net: &Net, nodes: &BTreeSet<String>) -> BTreeSet<String> {
    net.edges
        .values()
        .filter(|e| !e.is_internal())
        .filter_map(|e| match (e.from.as_ref(), e.to.as_ref()) {
            (Some(f), Some(t)) if nodes.contains(t) && !nodes.contains(f) => Some(f.clone()),
            (Some(f), Some(t)) if nodes.contains(f) && !nodes.contains(t) => Some(t.clone()),
            _ => None,
        })
        .collect()
}

fn incoming_lanes(net: &Net, site: &Site) -> usize {
    site.nodes.iter().filter_map(|n| net.junctions.get(n)).map(|j| j.incoming_lanes.len()).sum()
}

fn single_site(net: &Net, id: &str) -> Site {
    let j = &net.junctions[id];
    Site {
        id: id.to_owned(),
        nodes: BTreeSet::from([id.to_owned()]),
        ring: BTreeSet::new(),
        centre: (j.x, j.y),
        roundabout: false,
    }
}

fn roundabout_sites(net: &Net) -> Vec<Site> {
    net.roundabouts
        .iter()
        .enumerate()
        .filter_map(|(i, r)| {
            let points: Vec<Point> =
                r.nodes.iter().filter_map(|n| net.junctions.get(n)).map(|j| (j.x, j.y)).collect();
            (!points.is_empty()).then(|| {
                let n = points.len() as f64;
                let centre = (
                    points.iter().map(|p| p.0).sum::<f64>() / n,
                    points.iter().map(|p| p.1).sum::<f64>() / n,
                );
                Site {
                    id: if i == 0 { "roundabout".into() } else { format!("roundabout{}", i + 1) },
                    nodes: r.nodes.iter().cloned().collect(),
                    ring: r.edges.iter().cloned().collect(),
                    centre,
                    roundabout: true,
                }
            })
        })
        .collect()
}

/// The junctions with three or more arms, as sites.
fn candidates(net: &Net) -> Vec<Site> {
    net.junctions
        .values()
        .filter(|j| j.kind != "dead_end")
        .map(|j| single_site(net, &j.id))
        .filter(|s| arms(net, &s.nodes).len() >= 3)
        .collect()
}

/// The site `id` names: a junction, or the roundabout one of whose nodes it is.
fn site_named(net: &Net, id: &str) -> Result<Site, String> {
    if let Some(ring) =
        roundabout_sites(net).into_iter().find(|s| s.nodes.contains(id) || s.id == id)
    {
        return Ok(ring);
    }
    let listing = || {
        let ids: Vec<String> = candidates(net).into_iter().map(|s| s.id).collect();
        if ids.is_empty() { "none".to_owned() } else { some_of(ids.iter().map(String::as_str)) }
    };
    if !net.junctions.contains_key(id) {
        return Err(format!(
            "--junction {id:?} is not a junction of the network; those with three or more arms: {}",
            listing()
        ));
    }
    let site = single_site(net, id);
    let arm_count = arms(net, &site.nodes).len();
    if arm_count < 3 {
        return Err(format!(
            "junction {id:?} has {arm_count} arm(s); a scenario needs three or more. Those with \
             three or more: {}",
            listing()
        ));
    }
    Ok(site)
}

/// The network's roundabout, else its junction with the most incoming lanes among those with
/// three or more arms (ties: the first id).
fn busiest_site(net: &Net) -> Result<Site, String> {
    if let Some(ring) = roundabout_sites(net).into_iter().next() {
        return Ok(ring);
    }
    candidates(net).into_iter().rev().max_by_key(|s| incoming_lanes(net, s)).ok_or_else(|| {
        format!(
            "no junction has three or more arms ({} junctions, none where three roads meet): \
                 cosim needs a junction with crossing or merging traffic",
            net.junctions.len()
        )
    })
}

/// The normal edges entering the site from outside, longest arm first.
fn entries<'a>(net: &'a Net, site: &Site) -> Vec<&'a Edge> {
    let mut entries: Vec<&Edge> = net
        .edges
        .values()
        .filter(|e| !e.is_internal() && !site.ring.contains(&e.id))
        .filter(|e| {
            e.to.as_ref().is_some_and(|t| site.nodes.contains(t))
                && e.from.as_ref().is_some_and(|f| !site.nodes.contains(f))
        })
        .collect();
    let length = |e: &Edge| e.lanes.first().map_or(0.0, |l| l.length);
    entries.sort_by(|a, b| length(b).total_cmp(&length(a)).then_with(|| a.id.cmp(&b.id)));
    entries
}

/// The normal edges leaving the site.
fn exits<'a>(net: &'a Net, site: &Site) -> Vec<&'a str> {
    net.edges
        .values()
        .filter(|e| !e.is_internal() && !site.ring.contains(&e.id))
        .filter(|e| {
            e.from.as_ref().is_some_and(|f| site.nodes.contains(f))
                && e.to.as_ref().is_some_and(|t| !site.nodes.contains(t))
        })
        .map(|e| e.id.as_str())
        .collect()
}

/// The ways from `entry` through the site to each exit but the U-turn back, in the order a
/// driver meets the exits (around a roundabout's ring; by id at a junction).
fn ways_through(net: &Net, site: &Site, entry: &Edge) -> Vec<Through> {
    let exits = exits(net, site);
    let u_turn = |exit: &str| net.edge(exit).and_then(|e| e.to.as_ref()) == entry.from.as_ref();
    let mut ways = Vec::new();
    // Breadth first along the ring (a plain junction has none): (edge, path so far, metres).
    let mut frontier = vec![(entry.id.clone(), vec![entry.id.clone()], 0.0)];
    let mut seen = BTreeSet::new();
    while let Some((edge, path, ring_m)) = frontier.pop() {
        let successors = net.connections.range((edge.clone(), String::new())..);
        for (_, next) in successors.take_while(|(from, _)| *from == edge) {
            let next = next.as_str();
            let mut path = path.clone();
            path.push(next.to_owned());
            if exits.contains(&next) && !u_turn(next) {
                ways.push(Through { turn: turn_of(net, &entry.id, next), edges: path, ring_m });
            } else if site.ring.contains(next) && seen.insert(next.to_owned()) {
                let length = net.edge(next).and_then(|e| e.lanes.first()).map_or(0.0, |l| l.length);
                frontier.push((next.to_owned(), path, ring_m + length));
            }
        }
        frontier.sort_by(|a, b| b.2.total_cmp(&a.2));
    }
    ways.sort_by(|a, b| a.ring_m.total_cmp(&b.ring_m).then_with(|| a.edges.cmp(&b.edges)));
    ways
}

/// The kind of turn SUMO gives the connection from `from` to `to` (a plain junction).
fn turn_of(net: &Net, from: &str, to: &str) -> Option<Turn> {
    let edge = net.edge(from)?;
    edge.lanes
        .iter()
        .filter_map(|l| net.lane_links.get(&l.id))
        .flatten()
        .filter(|link| crate::sumo::net::edge_of(&link.to_lane) == to)
        .find_map(|link| match link.dir.as_deref() {
            Some("l" | "L") => Some(Turn::Left),
            Some("s") => Some(Turn::Straight),
            Some("r" | "R") => Some(Turn::Right),
            _ => None,
        })
}

/// The ego's route by the rules: the `turn` from the entry with the longest arm that has one.
fn choose_route(
    net: &Net,
    site: &Site,
    entries: &[&Edge],
    turn: Option<Turn>,
) -> Result<(Vec<String>, String), String> {
    let wanted = |ways: &[Through]| -> Option<(Through, String)> {
        if site.roundabout {
            let (index, name) = match turn {
                None | Some(Turn::Straight) => (1, "the second exit"),
                Some(Turn::Right) => (0, "the first exit"),
                Some(Turn::Left) => (ways.len().checked_sub(1)?, "the last exit before the U-turn"),
            };
            ways.get(index).map(|w| (w.clone(), name.to_owned()))
        } else {
            let turn = turn.unwrap_or(Turn::Left);
            let name = format!("a {:?} turn", turn).to_lowercase();
            ways.iter().find(|w| w.turn == Some(turn)).map(|w| (w.clone(), name))
        }
    };
    let mut offered = Vec::new();
    for (rank, entry) in entries.iter().enumerate() {
        let ways = ways_through(net, site, entry);
        if let Some((way, name)) = wanted(&ways) {
            let length = entry.lanes.first().map_or(0.0, |l| l.length);
            let why = if rank == 0 {
                format!("{name} from the longest arm ({}, {length:.1} m)", entry.id)
            } else {
                format!(
                    "{name} from the longest arm that has one ({}, {length:.1} m; {} longer arm(s) have none)",
                    entry.id, rank
                )
            };
            return Ok((way.edges, why));
        }
        let kinds: Vec<String> = ways
            .iter()
            .map(|w| match w.turn {
                Some(t) if !site.roundabout => {
                    format!("{} to {}", format!("{t:?}").to_lowercase(), w.edges.last().unwrap())
                }
                _ => format!("to {}", w.edges.last().unwrap()),
            })
            .collect();
        offered.push(format!(
            "{}: {}",
            entry.id,
            if kinds.is_empty() { "none".into() } else { kinds.join(", ") }
        ));
    }
    Err(format!(
        "no entry into junction {} has {}; the ways through it are {}. Pass --turn or --route",
        site.id,
        match turn {
            Some(t) => format!("a {t:?} turn").to_lowercase(),
            None if site.roundabout => "a second exit".to_owned(),
            None => "a left turn".to_owned(),
        },
        if offered.is_empty() { "none".to_owned() } else { offered.join("; ") }
    ))
}

/// Random flows on every arm: each arm's vehicles draw their exit uniformly.
fn flows(net: &Net, site: &Site, entries: &[&Edge]) -> String {
    let mut text = String::from(
        "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<!-- Made by `cosim scenario new`: a flow on every \
         arm of the junction, each vehicle drawing its exit uniformly from the others and its \
         driver from the vType distribution \"traffic\". Probabilities are insertions per \
         second; scale them all with the scenario's traffic.density. -->\n<routes>\n",
    );
    let arms: Vec<(usize, &Edge, Vec<Through>)> = entries
        .iter()
        .enumerate()
        .map(|(i, entry)| (i, *entry, ways_through(net, site, entry)))
        .filter(|(_, _, ways)| !ways.is_empty())
        .collect();
    for (i, _, ways) in &arms {
        let _ = writeln!(text, "    <routeDistribution id=\"arm{i}\">");
        for (k, way) in ways.iter().enumerate() {
            let _ = writeln!(
                text,
                "        <route id=\"arm{i}_{k}\" edges=\"{}\" probability=\"1\"/>",
                xml_escape(&way.edges.join(" "))
            );
        }
        let _ = writeln!(text, "    </routeDistribution>");
    }
    for (i, entry, _) in &arms {
        let _ = writeln!(
            text,
            "    <flow id=\"{}\" type=\"traffic\" route=\"arm{i}\" begin=\"0\" end=\"86400\" \
             probability=\"{}\" departLane=\"best\" departSpeed=\"max\"/>",
            xml_escape(&entry.id),
            arm_flow_per_s(entries.len())
        );
    }
    text.push_str("</routes>\n");
    text
}

fn xml_escape(text: &str) -> String {
    text.replace('&', "&amp;").replace('"', "&quot;").replace('<', "&lt;")
}

/// The traffic's drivers: ordinary SUMO drivers and the anomalous ones cosim's
/// `traffic.anomalous_share` draws.
fn traffic_types() -> String {
    "<?xml version=\"1.0\" encoding=\"UTF-8\"?>
<!-- Made by `cosim scenario new`. traffic: the distribution every generated flow draws from
     (cosim rewrites its probabilities from traffic.anomalous_share); car: an ordinary SUMO
     driver (Krauss, driver imperfection 0.5, speedFactor normc(0.83, 0.1, 0.6, 1.0) of the
     limit); anomalous: the same driver ignoring right of way. -->
<additional>
    <vType id=\"car\" vClass=\"passenger\" length=\"5\" width=\"1.8\" accel=\"2.6\" decel=\"4.5\" sigma=\"0.5\"
           speedFactor=\"normc(0.83,0.1,0.6,1.0)\" lcStrategic=\"3\" color=\"200,200,200\"/>
    <vType id=\"anomalous\" vClass=\"passenger\" length=\"5\" width=\"1.8\" accel=\"2.6\" decel=\"4.5\"
           sigma=\"0.5\" speedFactor=\"normc(0.83,0.1,0.6,1.0)\" lcStrategic=\"3\" impatience=\"1\"
           jmIgnoreFoeProb=\"1\" jmIgnoreFoeSpeed=\"50\" jmIgnoreJunctionFoeProb=\"1\" jmTimegapMinor=\"0\"
           color=\"255,140,0\"/>
    <vTypeDistribution id=\"traffic\" vTypes=\"car anomalous\" probabilities=\"1 0\"/>
</additional>
"
    .to_owned()
}

/// The vType ids of the generated drivers (and the distribution they are drawn from).
const TRAFFIC_TYPE_IDS: [&str; 3] = ["traffic", "car", "anomalous"];

/// What the network's own demand files hold that a scenario needs to know.
struct OwnDemand {
    /// The earliest departure, seconds.
    earliest_s: f64,
    /// The vType (and vTypeDistribution) ids they define.
    vtypes: Vec<String>,
}

/// The network's own demand files, after checking that some of their vehicles pass the
/// junction (a route, trip or flow naming an edge entering or leaving it).
fn demand_near(
    net: &Net,
    site: &Site,
    entries: &[&Edge],
    files: &[PathBuf],
) -> Result<OwnDemand, String> {
    let near: BTreeSet<&str> =
        entries.iter().map(|e| e.id.as_str()).chain(exits(net, site)).collect();
    let mut earliest = f64::INFINITY;
    let mut passes = false;
    let mut routes_by_id: BTreeMap<String, bool> = BTreeMap::new();
    let mut vtypes = Vec::new();
    for file in files {
        if !file.is_file() {
            return Err(format!("--routes {}: no such file", file.display()));
        }
        xml::read_elements(file, |el| {
            let named = ["edges", "from", "to", "via"]
                .iter()
                .filter_map(|k| el.attr(k))
                .flat_map(str::split_whitespace)
                .any(|e| near.contains(e));
            match el.name.as_str() {
                "route" => {
                    if let Some(id) = el.attr("id") {
                        routes_by_id.insert(id.to_owned(), named);
                    }
                    passes |= named;
                }
                "vType" | "vTypeDistribution" => vtypes.extend(el.attr("id").map(str::to_owned)),
                "vehicle" | "trip" | "flow" | "person" => {
                    passes |= named
                        || el.attr("route").is_some_and(|r| routes_by_id.get(r) == Some(&true));
                    if let Some(t) =
                        el.attr("depart").or(el.attr("begin")).and_then(|t| t.parse().ok())
                    {
                        earliest = f64::min(earliest, t);
                    }
                }
                _ => {}
            }
        })
        .map_err(|e| e.to_string())?;
    }
    if !passes {
        return Err(format!(
            "no vehicle of --routes {} comes near junction {}: none of their routes, trips or \
             flows uses an edge entering or leaving it ({}). Give demand that passes it, or leave \
             --routes out for random flows on every arm",
            files.iter().map(|p| p.display().to_string()).collect::<Vec<_>>().join(", "),
            site.id,
            near.into_iter().collect::<Vec<_>>().join(", ")
        ));
    }
    Ok(OwnDemand { earliest_s: if earliest.is_finite() { earliest } else { 0.0 }, vtypes })
}
