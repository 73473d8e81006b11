//! A SUMO network (`.net.xml`) as cosim needs it: edges, their lanes (length and shape), the
//! connections between edges, the junctions, roundabouts and signal programmes. Read once per
//! scenario with quick-xml.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

use super::xml::{self, Node, XmlError};

#[derive(Debug, thiserror::Error)]
pub enum NetError {
    #[error(transparent)]
    Xml(#[from] XmlError),
    #[error("{}: {message}", path.display())]
    Invalid { path: PathBuf, message: String },
}

/// SUMO's lane width where a net does not give one, metres.
pub const DEFAULT_LANE_WIDTH_M: f64 = 3.2;

/// A point in the net's frame, metres.
pub type Point = (f64, f64);

#[derive(Debug, Clone)]
pub struct Lane {
    pub id: String,
    pub index: usize,
    pub length: f64,
    pub speed: f64,
    /// Metres (SUMO's default 3.2 where the net does not say).
    pub width: f64,
    pub shape: Vec<Point>,
}

#[derive(Debug, Clone)]
pub struct Edge {
    pub id: String,
    /// `None` for a normal edge, else SUMO's function (`internal`, `walkingarea`, ...).
    pub function: Option<String>,
    /// The junctions it leaves and enters (normal edges).
    pub from: Option<String>,
    pub to: Option<String>,
    pub lanes: Vec<Lane>,
}

impl Edge {
    pub fn is_internal(&self) -> bool {
        self.function.is_some()
    }
}

#[derive(Debug, Clone)]
pub struct Net {
    pub path: PathBuf,
    /// Every edge by id, internal ones included.
    pub edges: BTreeMap<String, Edge>,
    /// `(from edge, to edge)` for every connection between normal edges.
    pub connections: BTreeSet<(String, String)>,
    /// Every connection lane to lane, internal lanes included, by the lane it leaves.
    pub lane_links: BTreeMap<String, Vec<LaneLink>>,
    /// Every junction but the internal ones, by id.
    pub junctions: BTreeMap<String, Junction>,
    /// The `<roundabout>` elements: each ring's junctions and edges.
    pub roundabouts: Vec<Roundabout>,
    /// The signal programmes (`<tlLogic>`), by traffic light id: the first programme of each.
    pub signals: BTreeMap<String, Programme>,
}

/// A connection from one lane: where it leads and the internal lane it runs through first.
#[derive(Debug, Clone, PartialEq)]
pub struct LaneLink {
    pub to_lane: String,
    pub via: Option<String>,
    /// SUMO's direction of the connection: `s` straight, `l` left, `r` right, ...
    pub dir: Option<String>,
    /// The traffic light controlling it and its index in the light's state string.
    pub signal: Option<(String, usize)>,
}

#[derive(Debug, Clone, PartialEq)]
pub struct Junction {
    pub id: String,
    /// SUMO's type: `priority`, `right_before_left`, `traffic_light`, `dead_end`, ...
    pub kind: String,
    pub x: f64,
    pub y: f64,
    /// The lanes entering it (normal lanes; internal ones are left out).
    pub incoming_lanes: Vec<String>,
}

#[derive(Debug, Clone, PartialEq)]
pub struct Roundabout {
    pub nodes: Vec<String>,
    pub edges: Vec<String>,
}

/// A traffic light's programme as the network defines it.
#[derive(Debug, Clone, PartialEq)]
pub struct Programme {
    /// SUMO's type: `static` (fixed times), `actuated`, `delay_based`, ...
    pub kind: String,
    /// Seconds into the cycle at which it starts (SUMO's `offset`).
    pub offset_s: f64,
    pub phases: Vec<Phase>,
}

/// One phase of a signal programme: seconds and the state of every link (`G`, `g`, `y`, `r`, ...).
#[derive(Debug, Clone, PartialEq)]
pub struct Phase {
    pub duration_s: f64,
    pub state: String,
}

impl Programme {
    /// The state of link `index` after the simulation step that ends at `time_s` (steps of
    /// `step_s`), for a fixed-time programme: a phase covers the steps ending after its start,
    /// up to and including its end, as SUMO switches them. `None` for other kinds, or an
    /// index the programme does not have.
    pub fn state_at(&self, time_s: f64, step_s: f64, index: usize) -> Option<u8> {
        let cycle: f64 = self.phases.iter().map(|p| p.duration_s).sum();
        if self.kind != "static" || cycle <= 0.0 {
            return None;
        }
        let mut at = (time_s - self.offset_s - step_s / 2.0).rem_euclid(cycle);
        for phase in &self.phases {
            if at < phase.duration_s {
                return phase.state.as_bytes().get(index).copied();
            }
            at -= phase.duration_s;
        }
        self.phases.last()?.state.as_bytes().get(index).copied()
    }
}

/// The ego's path along a route, as the lanes go (internal junction lanes included).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RoutePath {
    /// From the start to the goal, metres.
    pub length_m: f64,
    /// From the start to the end of the first edge (the first junction, where the first
    /// conflicts are), metres.
    pub approach_m: f64,
}

impl Net {
    pub fn load(path: &Path) -> Result<Net, NetError> {
        let mut reader = NetReader {
            net: Net {
                path: path.to_owned(),
                edges: BTreeMap::new(),
                connections: BTreeSet::new(),
                lane_links: BTreeMap::new(),
                junctions: BTreeMap::new(),
                roundabouts: Vec::new(),
                signals: BTreeMap::new(),
            },
            current_edge: None,
            current_signal: None,
            bad: None,
            saw_net: false,
        };
        xml::read_nodes(path, |node| match node {
            Node::Element(el) => reader.element(el),
            Node::End("edge") => {
                if let Some(edge) = reader.current_edge.take() {
                    reader.net.edges.insert(edge.id.clone(), edge);
                }
            }
            Node::End("tlLogic") => reader.current_signal = None,
            Node::End(_) => {}
        })?;
        let invalid = |message: String| NetError::Invalid { path: path.to_owned(), message };
        if let Some(message) = reader.bad {
            return Err(invalid(message));
        }
        if !reader.saw_net {
            return Err(invalid("no <net> element: not a SUMO network file".into()));
        }
        Ok(reader.net)
    }

    /// A normal (non-internal) edge by id.
    pub fn edge(&self, id: &str) -> Option<&Edge> {
        self.edges.get(id).filter(|e| !e.is_internal())
    }

    pub fn normal_edge_ids(&self) -> impl Iterator<Item = &str> {
        self.edges.values().filter(|e| !e.is_internal()).map(|e| e.id.as_str())
    }

    pub fn connected(&self, from: &str, to: &str) -> bool {
        self.connections.contains(&(from.to_owned(), to.to_owned()))
    }

    /// The other normal edges that enter the junction `edge` leads to and go straight on
    /// through it, each with the edge it continues into, sorted by id.
    pub fn crossing_entries(&self, edge: &str) -> Vec<(&Edge, &str)> {
        let Some(junction) = self.edge(edge).and_then(|e| e.to.as_deref()) else {
            return Vec::new();
        };
        self.edges
            .values()
            .filter(|e| !e.is_internal() && e.id != edge && e.to.as_deref() == Some(junction))
            .filter_map(|e| self.straight_on(e).map(|next| (e, next)))
            .collect()
    }

    /// The edge that `edge` continues into straight on (a connection of direction `s`).
    fn straight_on(&self, edge: &Edge) -> Option<&str> {
        edge.lanes
            .iter()
            .filter_map(|lane| self.lane_links.get(&lane.id))
            .flatten()
            .find(|l| l.dir.as_deref() == Some("s"))
            .map(|l| edge_of(&l.to_lane))
    }

    /// The traffic light and link index on the way from lane `lane` into edge `to` (from
    /// another lane of its edge where that lane has no such way, as a lane change would).
    pub fn signal_on_way(&self, lane: &str, to: &str) -> Option<(&str, usize)> {
        let edge = self.edges.get(edge_of(lane))?;
        let own = self.lane_links.get(lane).into_iter().flatten();
        let others = edge.lanes.iter().filter_map(|l| self.lane_links.get(&l.id)).flatten();
        own.chain(others)
            .find(|link| edge_of(&link.to_lane) == to)
            .and_then(|link| link.signal.as_ref())
            .map(|(tl, index)| (tl.as_str(), *index))
    }

    /// The cycle of the light on the way from edge `from` into `to`, seconds.
    pub fn cycle_s(&self, from: &str, to: &str) -> Option<f64> {
        let first = self.edge(from)?.lanes.first()?;
        let (tl, _) = self.signal_on_way(&first.id, to)?;
        Some(self.signals.get(tl)?.phases.iter().map(|p| p.duration_s).sum())
    }

    /// The longest time, seconds, that the light on the way from edge `from` into `to` stays
    /// other than green in its programme's cycle (`None` where no light controls it).
    pub fn longest_red_s(&self, from: &str, to: &str) -> Option<f64> {
        let first = self.edge(from)?.lanes.first()?;
        let (tl, index) = self.signal_on_way(&first.id, to)?;
        let phases = &self.signals.get(tl)?.phases;
        let green = |p: &Phase| matches!(p.state.as_bytes().get(index), Some(b'G' | b'g'));
        // Runs of non-green phases around the cycle (twice round, so a run may wrap).
        let (mut longest, mut run) = (0.0_f64, 0.0);
        for phase in phases.iter().chain(phases.iter()) {
            run = if green(phase) { 0.0 } else { run + phase.duration_s };
            longest = longest.max(run);
        }
        let cycle: f64 = phases.iter().map(|p| p.duration_s).sum();
        Some(longest.min(cycle))
    }

    /// A lane by id (internal lanes included).
    pub fn lane(&self, id: &str) -> Option<&Lane> {
        self.edges.get(edge_of(id))?.lanes.iter().find(|l| l.id == id)
    }

    /// The path along `route` from `start_pos_m` on its first edge's first lane to
    /// `goal_distance_m` along its last edge, through the junctions' internal lanes: from
    /// each lane the connection to the next edge from that lane where there is one (else from
    /// another lane of the edge, as a lane change would). `None` where the route breaks.
    pub fn route_path(
        &self,
        route: &[String],
        start_pos_m: f64,
        goal_distance_m: f64,
    ) -> Option<RoutePath> {
        let first = self.edge(route.first()?)?.lanes.first()?;
        let approach_m = first.length - start_pos_m;
        let (mut lane, mut length_m) = (first, -start_pos_m);
        for next in &route[1..] {
            length_m += lane.length;
            let edge_lanes = &self.edges.get(edge_of(&lane.id))?.lanes;
            let candidates =
                std::iter::once(lane).chain(edge_lanes.iter().filter(|l| l.id != lane.id));
            let (through, to) =
                candidates.filter_map(|from| self.crossing(&from.id, next)).next()?;
            length_m += through;
            lane = self.lane(&to)?;
        }
        Some(RoutePath { length_m: length_m + goal_distance_m, approach_m })
    }

    /// The internal lanes' length from `lane` into edge `to`, and the lane reached there.
    fn crossing(&self, lane: &str, to: &str) -> Option<(f64, String)> {
        let link = self.lane_links.get(lane)?.iter().find(|l| edge_of(&l.to_lane) == to)?;
        let mut length = 0.0;
        let mut via = link.via.clone();
        // An internal lane may lead through another (junctions with internal stop points).
        while let Some(internal) = via {
            length += self.lane(&internal)?.length;
            via = self
                .lane_links
                .get(&internal)
                .and_then(|links| links.iter().find(|l| edge_of(&l.to_lane) == to))
                .and_then(|l| l.via.clone());
        }
        Some((length, link.to_lane.clone()))
    }
}

/// The edge a lane belongs to.
pub fn edge_of(lane: &str) -> &str {
    lane.rsplit_once('_').map_or(lane, |(edge, _)| edge)
}

/// The junction an internal lane (`:<junction>_<link>_<lane>`) lies on; `None` for a lane of
/// a normal edge.
pub fn junction_of(lane: &str) -> Option<&str> {
    edge_of(lane).strip_prefix(':')?.rsplit_once('_').map(|(junction, _)| junction)
}

/// A network being read, element by element, and where the reader is in it.
struct NetReader {
    net: Net,
    /// The `<edge>` whose lanes are being read.
    current_edge: Option<Edge>,
    /// The `<tlLogic>` whose phases are being read (none for a light's later programmes).
    current_signal: Option<String>,
    /// The first bad value found.
    bad: Option<String>,
    saw_net: bool,
}

impl NetReader {
    fn element(&mut self, el: &xml::Element) {
        match el.name.as_str() {
            "net" => self.saw_net = true,
            "edge" => self.edge(el),
            "lane" => match (self.current_edge.as_mut(), lane(el)) {
                (Some(edge), Ok(lane)) => edge.lanes.push(lane),
                (_, Err(message)) => {
                    self.bad.get_or_insert(message);
                }
                (None, Ok(_)) => {}
            },
            "connection" => self.connection(el),
            "junction" => self.junction(el),
            "roundabout" => {
                let list = |key| {
                    el.attr(key).unwrap_or_default().split_whitespace().map(str::to_owned).collect()
                };
                self.net
                    .roundabouts
                    .push(Roundabout { nodes: list("nodes"), edges: list("edges") });
            }
            "tlLogic" => self.signal(el),
            "phase" => {
                if let Some(programme) =
                    self.current_signal.as_ref().and_then(|id| self.net.signals.get_mut(id))
                    && let (Some(duration_s), Some(state)) =
                        (el.attr("duration").and_then(|d| d.parse().ok()), el.attr("state"))
                {
                    programme.phases.push(Phase { duration_s, state: state.to_owned() });
                }
            }
            _ => {}
        }
    }

    fn edge(&mut self, el: &xml::Element) {
        let id = el.attr("id").unwrap_or_default().to_owned();
        let function = el.attr("function").filter(|f| *f != "normal").map(str::to_owned);
        let (from, to) = (el.attr("from").map(str::to_owned), el.attr("to").map(str::to_owned));
        let edge = Edge { id, function, from, to, lanes: Vec::new() };
        if el.has_children {
            self.current_edge = Some(edge);
        } else {
            self.net.edges.insert(edge.id.clone(), edge);
        }
    }

    fn connection(&mut self, el: &xml::Element) {
        let (Some(from), Some(to)) = (el.attr("from"), el.attr("to")) else { return };
        if !from.starts_with(':') {
            self.net.connections.insert((from.to_owned(), to.to_owned()));
        }
        let (Some(from_lane), Some(to_lane)) = (el.attr("fromLane"), el.attr("toLane")) else {
            return;
        };
        let signal = el
            .attr("tl")
            .zip(el.attr("linkIndex"))
            .and_then(|(tl, index)| Some((tl.to_owned(), index.parse().ok()?)));
        let link = LaneLink {
            to_lane: format!("{to}_{to_lane}"),
            via: el.attr("via").map(str::to_owned),
            dir: el.attr("dir").map(str::to_owned),
            signal,
        };
        self.net.lane_links.entry(format!("{from}_{from_lane}")).or_default().push(link);
    }

    fn junction(&mut self, el: &xml::Element) {
        let kind = el.attr("type").unwrap_or_default();
        let coordinate = |key| el.attr(key).and_then(|v| v.parse::<f64>().ok());
        let (Some(id), Some(x), Some(y)) = (el.attr("id"), coordinate("x"), coordinate("y")) else {
            return;
        };
        if kind == "internal" {
            return;
        }
        let incoming_lanes = el
            .attr("incLanes")
            .unwrap_or_default()
            .split_whitespace()
            .filter(|l| !l.starts_with(':'))
            .map(str::to_owned)
            .collect();
        let (id, kind) = (id.to_owned(), kind.to_owned());
        self.net.junctions.insert(id.clone(), Junction { id, kind, x, y, incoming_lanes });
    }

    /// A light's first programme is the one SUMO runs unless told otherwise: later ones are
    /// skipped.
    fn signal(&mut self, el: &xml::Element) {
        let id = el.attr("id").unwrap_or_default().to_owned();
        self.current_signal = (!self.net.signals.contains_key(&id)).then(|| {
            let programme = Programme {
                kind: el.attr("type").unwrap_or("static").to_owned(),
                offset_s: el.attr("offset").and_then(|o| o.parse().ok()).unwrap_or(0.0),
                phases: Vec::new(),
            };
            self.net.signals.insert(id.clone(), programme);
            id
        });
    }
}

fn lane(el: &xml::Element) -> Result<Lane, String> {
    let id = el.attr("id").unwrap_or_default().to_owned();
    let number = |key: &str| -> Result<f64, String> {
        el.attr(key)
            .ok_or_else(|| format!("lane {id:?} has no {key}"))?
            .parse::<f64>()
            .map_err(|_| format!("lane {id:?}: {key} is not a number"))
    };
    let shape = parse_shape(el.attr("shape").unwrap_or_default())
        .ok_or_else(|| format!("lane {id:?}: shape is not a list of x,y points"))?;
    let width = el.attr("width").and_then(|w| w.parse().ok()).unwrap_or(DEFAULT_LANE_WIDTH_M);
    Ok(Lane {
        index: number("index")? as usize,
        length: number("length")?,
        speed: number("speed")?,
        width,
        shape,
        id,
    })
}

/// SUMO's shape syntax: `x,y x,y ...` (a third coordinate, if any, is dropped).
pub fn parse_shape(text: &str) -> Option<Vec<Point>> {
    text.split_whitespace()
        .map(|pair| {
            let mut parts = pair.split(',').map(str::parse::<f64>);
            match (parts.next(), parts.next()) {
                (Some(Ok(x)), Some(Ok(y))) => Some((x, y)),
                _ => None,
            }
        })
        .collect()
}

impl Lane {
    /// The longitudinal coordinate of `point` along the lane, metres of its drawn shape from
    /// its start: the point projected onto the nearest segment, the first and last segments
    /// extended beyond the lane's ends (as highway-env's `lane.local_coordinates(p)[0]`).
    pub fn longitudinal(&self, point: Point) -> f64 {
        let n = self.shape.len();
        let mut best = (f64::INFINITY, 0.0);
        let mut offset = 0.0;
        for (i, w) in self.shape.windows(2).enumerate() {
            let (a, b) = (w[0], w[1]);
            let len = seg_len(a, b);
            if len == 0.0 {
                continue;
            }
            let (dx, dy) = ((b.0 - a.0) / len, (b.1 - a.1) / len);
            let along = (point.0 - a.0) * dx + (point.1 - a.1) * dy;
            let lo = if i == 0 { f64::NEG_INFINITY } else { 0.0 };
            let hi = if i + 2 == n { f64::INFINITY } else { len };
            let t = along.clamp(lo, hi);
            let across =
                ((point.0 - a.0 - t * dx).powi(2) + (point.1 - a.1 - t * dy).powi(2)).sqrt();
            if across < best.0 {
                best = (across, offset + t);
            }
            offset += len;
        }
        best.1
    }

    /// The point at lane position `pos` (metres from the lane's start, SUMO's length scaled
    /// onto the drawn shape).
    pub fn point_at(&self, pos: f64) -> Point {
        let geometric: f64 = self.shape.windows(2).map(|w| seg_len(w[0], w[1])).sum();
        let mut left = if self.length > 0.0 { pos * geometric / self.length } else { 0.0 };
        for w in self.shape.windows(2) {
            let len = seg_len(w[0], w[1]);
            if left <= len && len > 0.0 {
                let t = left / len;
                return (w[0].0 + t * (w[1].0 - w[0].0), w[0].1 + t * (w[1].1 - w[0].1));
            }
            left -= len;
        }
        self.shape.last().copied().unwrap_or_default()
    }

    /// The lane position (metres from the lane's start) of the last point on the lane whose
    /// straight-line distance from `centre` is `distance`, searching from the lane's end
    /// backwards. `None` when no point of the lane is that far.
    pub fn position_at_distance_from(&self, centre: Point, distance: f64) -> Option<f64> {
        let dist = |p: Point| ((p.0 - centre.0).powi(2) + (p.1 - centre.1).powi(2)).sqrt();
        let geometric: f64 = self.shape.windows(2).map(|w| seg_len(w[0], w[1])).sum();
        // SUMO's lane length may differ from the drawn shape's length; positions scale.
        let scale = if geometric > 0.0 { self.length / geometric } else { 1.0 };
        let mut end_offset = geometric;
        for w in self.shape.windows(2).rev() {
            let (a, b) = (w[0], w[1]);
            let len = seg_len(a, b);
            let (da, db) = (dist(a), dist(b));
            if (da - distance) * (db - distance) <= 0.0 && len > 0.0 {
                // Bisect along the segment: distance from the centre is continuous there.
                let (mut lo, mut hi) = (0.0_f64, 1.0_f64);
                let at = |t: f64| dist((a.0 + t * (b.0 - a.0), a.1 + t * (b.1 - a.1)));
                let increasing_towards_b = db >= da;
                for _ in 0..60 {
                    let mid = 0.5 * (lo + hi);
                    if (at(mid) < distance) == increasing_towards_b { lo = mid } else { hi = mid }
                }
                let t = 0.5 * (lo + hi);
                return Some((end_offset - len + t * len) * scale);
            }
            end_offset -= len;
        }
        None
    }
}

fn seg_len(a: Point, b: Point) -> f64 {
    ((b.0 - a.0).powi(2) + (b.1 - a.1).powi(2)).sqrt()
}
