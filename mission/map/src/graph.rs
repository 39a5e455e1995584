//! The robot's graph map (paper 2.3): landmarks as nodes, corridors as arcs that carry a map
//! direction and a length.
//!
//! The robot has no coordinates, only this graph: at a landmark it picks the arc to the next
//! landmark and follows the arc's map direction with its compass. A map direction is a compass
//! bearing in radians (clockwise from north, so east is π/2), kept in [-π, π); lengths are in cm.
//! The map may be wrong about directions ([`GraphMap::rotated`]): the robot must cope.
//!
//! Arcs are undirected: each is stored once, from the smaller ID to the larger, and read in
//! either direction (the reverse bearing is the forward one plus π).
//!
//! Node positions come from the drawing and serve drawing, planning from the start and tests;
//! the robot's modules use only IDs, bearings and lengths.

use frames::{LandmarkId, MAX_PATH, angle_difference, wrap_angle};
use nalgebra::Point2;
use std::f64::consts::PI;

/// A landmark on the map.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Node {
    /// Its ID.
    pub id: LandmarkId,
    /// Where it is drawn, in world cm (x east, y north).
    pub position: Point2<f64>,
}

/// A corridor between two landmarks, read from `from` to `to`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GraphArc {
    /// The landmark it leaves.
    pub from: LandmarkId,
    /// The landmark it reaches.
    pub to: LandmarkId,
    /// Map direction from `from` to `to`: compass bearing in radians, in [-π, π).
    pub heading_rad: f64,
    /// Length in cm.
    pub length_cm: f64,
}

impl GraphArc {
    /// The same corridor read from `to` to `from`: the bearing turns by π.
    pub fn reversed(&self) -> GraphArc {
        GraphArc {
            from: self.to,
            to: self.from,
            heading_rad: wrap_angle(self.heading_rad + PI),
            length_cm: self.length_cm,
        }
    }
}

/// Why a set of nodes and arcs is not a graph map.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum GraphError {
    /// Two nodes share an ID.
    #[error("landmark {0} is listed twice")]
    DuplicateNode(LandmarkId),
    /// An arc names a landmark that is not a node.
    #[error("an arc names landmark {0}, which is not on the map")]
    UnknownNode(LandmarkId),
    /// An arc starts and ends at the same landmark.
    #[error("an arc joins landmark {0} to itself")]
    SelfLoop(LandmarkId),
    /// Two arcs join the same pair of landmarks.
    #[error("landmarks {0} and {1} are joined twice")]
    DuplicateArc(LandmarkId, LandmarkId),
    /// An arc's length is not a positive finite number, or its bearing is not finite.
    #[error("the arc from {0} to {1} has a non-finite bearing or a length that is not positive")]
    BadArc(LandmarkId, LandmarkId),
}

/// Why a landmark path cannot be a mission's: the one check the scenario loader and the mission
/// share, so that a scenario that loads is a mission that starts.
#[derive(Clone, Copy, Debug, PartialEq, Eq, thiserror::Error)]
pub enum PathError {
    /// Fewer than [`MIN_PATH`] landmarks: a mission needs where it starts and where it goes.
    #[error("the landmark path needs at least {MIN_PATH} landmarks, it has {0}")]
    TooShort(usize),
    /// More than a control frame carries ([`MAX_PATH`]).
    #[error("the landmark path has {0} landmarks, at most {MAX_PATH} are supported")]
    TooLong(usize),
    /// Two consecutive landmarks are not joined by an arc.
    #[error(
        "landmarks {from} and {to} are consecutive in the path but no corridor joins them on the \
         map"
    )]
    NotAdjacent {
        /// The index in the path of `to`, the second of the two.
        index: usize,
        /// The landmark before.
        from: LandmarkId,
        /// The landmark not joined to it.
        to: LandmarkId,
    },
}

/// The fewest landmarks a path carries: where the mission starts and where it goes.
pub const MIN_PATH: usize = 2;

/// The graph map: nodes sorted by ID, arcs stored once each from the smaller ID to the larger.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct GraphMap {
    nodes: Vec<Node>,
    arcs: Vec<GraphArc>,
}

impl GraphMap {
    /// Builds a map. Arcs may be given in either direction; each pair may be joined once.
    pub fn new(mut nodes: Vec<Node>, arcs: Vec<GraphArc>) -> Result<GraphMap, GraphError> {
        nodes.sort_by_key(|node| node.id);
        if let Some(pair) = nodes.windows(2).find(|pair| pair[0].id == pair[1].id) {
            return Err(GraphError::DuplicateNode(pair[0].id));
        }
        let mut canonical = Vec::with_capacity(arcs.len());
        for arc in arcs {
            for end in [arc.from, arc.to] {
                if nodes.binary_search_by_key(&end, |node| node.id).is_err() {
                    return Err(GraphError::UnknownNode(end));
                }
            }
            if arc.from == arc.to {
                return Err(GraphError::SelfLoop(arc.from));
            }
            if !arc.heading_rad.is_finite() || !arc.length_cm.is_finite() || arc.length_cm <= 0.0 {
                return Err(GraphError::BadArc(arc.from, arc.to));
            }
            let arc = GraphArc {
                heading_rad: wrap_angle(arc.heading_rad),
                ..arc
            };
            canonical.push(if arc.from < arc.to {
                arc
            } else {
                arc.reversed()
            });
        }
        canonical.sort_by_key(|arc| (arc.from, arc.to));
        if let Some(pair) = canonical
            .windows(2)
            .find(|pair| (pair[0].from, pair[0].to) == (pair[1].from, pair[1].to))
        {
            return Err(GraphError::DuplicateArc(pair[0].from, pair[0].to));
        }
        Ok(GraphMap {
            nodes,
            arcs: canonical,
        })
    }

    /// Every landmark, sorted by ID.
    pub fn nodes(&self) -> &[Node] {
        &self.nodes
    }

    /// Every arc once, from the smaller ID to the larger, sorted.
    pub fn arcs(&self) -> &[GraphArc] {
        &self.arcs
    }

    /// The landmark `id`, if it is on the map.
    pub fn node(&self, id: LandmarkId) -> Option<&Node> {
        self.nodes
            .binary_search_by_key(&id, |node| node.id)
            .ok()
            .map(|index| &self.nodes[index])
    }

    /// Whether landmark `id` is on the map.
    pub fn contains(&self, id: LandmarkId) -> bool {
        self.node(id).is_some()
    }

    /// The arc joining `from` and `to`, read from `from`; `None` when they are not adjacent.
    pub fn arc(&self, from: LandmarkId, to: LandmarkId) -> Option<GraphArc> {
        let key = if from < to { (from, to) } else { (to, from) };
        let index = self
            .arcs
            .binary_search_by_key(&key, |arc| (arc.from, arc.to))
            .ok()?;
        let arc = self.arcs[index];
        Some(if arc.from == from {
            arc
        } else {
            arc.reversed()
        })
    }

    /// Map direction from `from` to the adjacent `to` (compass bearing, radians, [-π, π)).
    pub fn heading(&self, from: LandmarkId, to: LandmarkId) -> Option<f64> {
        self.arc(from, to).map(|arc| arc.heading_rad)
    }

    /// Length in cm of the arc joining `from` and `to`.
    pub fn length(&self, from: LandmarkId, to: LandmarkId) -> Option<f64> {
        self.arc(from, to).map(|arc| arc.length_cm)
    }

    /// Every arc leaving `id`, read from `id`, sorted by the landmark it reaches.
    pub fn arcs_from(&self, id: LandmarkId) -> Vec<GraphArc> {
        let mut out: Vec<GraphArc> = self
            .arcs
            .iter()
            .filter_map(|arc| {
                if arc.from == id {
                    Some(*arc)
                } else if arc.to == id {
                    Some(arc.reversed())
                } else {
                    None
                }
            })
            .collect();
        out.sort_by_key(|arc| arc.to);
        out
    }

    /// The landmarks adjacent to `id`, sorted (empty for an unknown ID).
    pub fn neighbours(&self, id: LandmarkId) -> Vec<LandmarkId> {
        self.arcs_from(id).into_iter().map(|arc| arc.to).collect()
    }

    /// The arc leaving `from` whose map direction is closest to `heading_rad`; ties go to the
    /// smaller ID. `None` when `from` has no arc.
    pub fn arc_nearest_heading(&self, from: LandmarkId, heading_rad: f64) -> Option<GraphArc> {
        self.arcs_from(from).into_iter().min_by(|a, b| {
            let da = angle_difference(heading_rad, a.heading_rad).abs();
            let db = angle_difference(heading_rad, b.heading_rad).abs();
            da.total_cmp(&db).then(a.to.cmp(&b.to))
        })
    }

    /// The landmark drawn nearest to `point` (world cm); ties go to the smaller ID.
    pub fn nearest_node(&self, point: Point2<f64>) -> Option<LandmarkId> {
        self.nodes
            .iter()
            .min_by(|a, b| {
                let da = (a.position - point).norm();
                let db = (b.position - point).norm();
                da.total_cmp(&db).then(a.id.cmp(&b.id))
            })
            .map(|node| node.id)
    }

    /// The shortest path by length from `from` to `to`, both ends included (`[from]` when they
    /// are equal); `None` when either is unknown or `to` cannot be reached.
    ///
    /// Dijkstra. Deterministic: landmarks are settled in order of (distance, ID) and a
    /// predecessor changes only on a strictly shorter distance, so among equally short paths
    /// the one through earlier-settled landmarks wins.
    pub fn shortest_path(&self, from: LandmarkId, to: LandmarkId) -> Option<Vec<LandmarkId>> {
        if !self.contains(from) || !self.contains(to) {
            return None;
        }
        let count = self.nodes.len();
        let index = |id: LandmarkId| {
            self.nodes
                .binary_search_by_key(&id, |node| node.id)
                .expect("arcs name known nodes")
        };
        let mut distance = vec![f64::INFINITY; count];
        let mut previous: Vec<Option<usize>> = vec![None; count];
        let mut settled = vec![false; count];
        distance[index(from)] = 0.0;
        loop {
            // The unsettled node with the least (distance, ID); nodes are sorted by ID.
            let current = (0..count)
                .filter(|&i| !settled[i] && distance[i].is_finite())
                .min_by(|&a, &b| distance[a].total_cmp(&distance[b]).then(a.cmp(&b)))?;
            settled[current] = true;
            if self.nodes[current].id == to {
                break;
            }
            for arc in self.arcs_from(self.nodes[current].id) {
                let next = index(arc.to);
                let candidate = distance[current] + arc.length_cm;
                if !settled[next] && candidate < distance[next] - 1e-9 {
                    distance[next] = candidate;
                    previous[next] = Some(current);
                }
            }
        }
        let mut path = vec![to];
        let mut at = index(to);
        while let Some(before) = previous[at] {
            path.push(self.nodes[before].id);
            at = before;
        }
        path.reverse();
        Some(path)
    }

    /// Whether `path` is a walk on the map: non-empty, every landmark known, consecutive ones
    /// adjacent.
    pub fn is_path(&self, path: &[LandmarkId]) -> bool {
        !path.is_empty()
            && path.iter().all(|&id| self.contains(id))
            && path
                .windows(2)
                .all(|pair| self.arc(pair[0], pair[1]).is_some())
    }

    /// Whether `path` can be a mission's: [`MIN_PATH`] to [`MAX_PATH`] landmarks, consecutive
    /// ones adjacent (so every one is on the map).
    pub fn check_path(&self, path: &[LandmarkId]) -> Result<(), PathError> {
        if path.len() < MIN_PATH {
            return Err(PathError::TooShort(path.len()));
        }
        if path.len() > MAX_PATH {
            return Err(PathError::TooLong(path.len()));
        }
        match (1..path.len()).find(|&i| self.arc(path[i - 1], path[i]).is_none()) {
            Some(index) => Err(PathError::NotAdjacent {
                index,
                from: path[index - 1],
                to: path[index],
            }),
            None => Ok(()),
        }
    }

    /// Total length in cm of `path`, or `None` when it is not a path.
    pub fn path_length(&self, path: &[LandmarkId]) -> Option<f64> {
        if !self.is_path(path) {
            return None;
        }
        Some(
            path.windows(2)
                .filter_map(|pair| self.length(pair[0], pair[1]))
                .sum(),
        )
    }

    /// A copy whose map directions are all turned by `rotation_rad` (clockwise-positive): a map
    /// that is wrong about the world by that angle. Nodes, lengths and topology are unchanged.
    pub fn rotated(&self, rotation_rad: f64) -> GraphMap {
        GraphMap {
            nodes: self.nodes.clone(),
            arcs: self
                .arcs
                .iter()
                .map(|arc| GraphArc {
                    heading_rad: wrap_angle(arc.heading_rad + rotation_rad),
                    ..*arc
                })
                .collect(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn id(value: u8) -> LandmarkId {
        LandmarkId(value)
    }

    fn node(value: u8, x: f64, y: f64) -> Node {
        Node {
            id: id(value),
            position: Point2::new(x, y),
        }
    }

    fn arc(from: u8, to: u8, heading_rad: f64, length_cm: f64) -> GraphArc {
        GraphArc {
            from: id(from),
            to: id(to),
            heading_rad,
            length_cm,
        }
    }

    /// 1 -east- 2 -south- 3, and a long way round 1 -south- 4 -east- 3 (longer).
    fn square() -> GraphMap {
        GraphMap::new(
            vec![
                node(1, 0.0, 100.0),
                node(2, 100.0, 100.0),
                node(3, 100.0, 0.0),
                node(4, 0.0, 0.0),
            ],
            vec![
                arc(1, 2, PI / 2.0, 100.0),
                arc(2, 3, PI, 100.0),
                arc(4, 1, 0.0, 100.0),
                arc(4, 3, PI / 2.0, 150.0),
            ],
        )
        .unwrap()
    }

    #[test]
    fn heading_reads_either_way_and_differs_by_half_a_turn() {
        let map = square();
        assert_eq!(map.heading(id(1), id(2)), Some(PI / 2.0));
        assert_eq!(map.heading(id(2), id(1)), Some(-PI / 2.0));
        assert_eq!(map.heading(id(1), id(4)), Some(-PI));
        assert_eq!(map.heading(id(1), id(3)), None);
    }

    #[test]
    fn neighbours_are_sorted_and_unknown_ids_have_none() {
        let map = square();
        assert_eq!(map.neighbours(id(1)), vec![id(2), id(4)]);
        assert_eq!(map.neighbours(id(3)), vec![id(2), id(4)]);
        assert!(map.neighbours(id(9)).is_empty());
        assert!(map.contains(id(4)));
        assert!(!map.contains(id(9)));
    }

    #[test]
    fn shortest_path_prefers_the_shorter_way_round() {
        let map = square();
        assert_eq!(
            map.shortest_path(id(4), id(2)),
            Some(vec![id(4), id(1), id(2)])
        );
        assert_eq!(
            map.shortest_path(id(1), id(3)),
            Some(vec![id(1), id(2), id(3)])
        );
        assert_eq!(map.shortest_path(id(2), id(2)), Some(vec![id(2)]));
        assert_eq!(map.shortest_path(id(2), id(9)), None);
    }

    #[test]
    fn shortest_path_breaks_ties_toward_the_smaller_id() {
        // 1 reaches 4 through 2 or through 3, both 200 cm.
        let map = GraphMap::new(
            (1..=4).map(|i| node(i, 0.0, 0.0)).collect(),
            vec![
                arc(1, 3, 0.0, 100.0),
                arc(1, 2, 0.0, 100.0),
                arc(3, 4, 0.0, 100.0),
                arc(2, 4, 0.0, 100.0),
            ],
        )
        .unwrap();
        assert_eq!(
            map.shortest_path(id(1), id(4)),
            Some(vec![id(1), id(2), id(4)])
        );
    }

    #[test]
    fn shortest_path_is_none_across_disconnected_parts() {
        let map = GraphMap::new(
            (1..=4).map(|i| node(i, 0.0, 0.0)).collect(),
            vec![arc(1, 2, 0.0, 100.0), arc(3, 4, 0.0, 100.0)],
        )
        .unwrap();
        assert_eq!(map.shortest_path(id(1), id(4)), None);
    }

    #[test]
    fn is_path_checks_adjacency_and_membership() {
        let map = square();
        let cases: &[(&[u8], bool)] = &[
            (&[1, 2, 3], true),
            (&[1], true),
            (&[1, 2, 1, 4], true),
            (&[], false),
            (&[1, 3], false),
            (&[1, 2, 9], false),
            (&[9], false),
        ];
        for (path, expected) in cases {
            let path: Vec<LandmarkId> = path.iter().map(|&i| id(i)).collect();
            assert_eq!(map.is_path(&path), *expected, "{path:?}");
        }
        assert_eq!(map.path_length(&[id(4), id(3), id(2)]), Some(250.0));
    }

    #[test]
    fn a_mission_path_has_two_to_thirty_two_adjacent_landmarks() {
        let map = square();
        let cases: &[(&[u8], Result<(), PathError>)] = &[
            (&[1, 2], Ok(())),
            (&[1, 2, 1, 4], Ok(())),
            (&[], Err(PathError::TooShort(0))),
            (&[1], Err(PathError::TooShort(1))),
            (
                &[1, 2, 3, 4, 9],
                Err(PathError::NotAdjacent {
                    index: 4,
                    from: id(4),
                    to: id(9),
                }),
            ),
            (&[1, 2].repeat(17), Err(PathError::TooLong(34))),
        ];
        for (path, expected) in cases {
            let path: Vec<LandmarkId> = path.iter().map(|&i| id(i)).collect();
            assert_eq!(map.check_path(&path), *expected, "{path:?}");
        }
        assert_eq!(
            PathError::TooShort(1).to_string(),
            "the landmark path needs at least 2 landmarks, it has 1"
        );
    }

    #[test]
    fn new_rejects_broken_graphs() {
        let nodes = || vec![node(1, 0.0, 0.0), node(2, 0.0, 0.0)];
        let cases = [
            (
                vec![node(1, 0.0, 0.0), node(1, 1.0, 0.0)],
                vec![],
                GraphError::DuplicateNode(id(1)),
            ),
            (
                nodes(),
                vec![arc(1, 3, 0.0, 1.0)],
                GraphError::UnknownNode(id(3)),
            ),
            (
                nodes(),
                vec![arc(1, 1, 0.0, 1.0)],
                GraphError::SelfLoop(id(1)),
            ),
            (
                nodes(),
                vec![arc(1, 2, 0.0, 1.0), arc(2, 1, PI, 1.0)],
                GraphError::DuplicateArc(id(1), id(2)),
            ),
            (
                nodes(),
                vec![arc(1, 2, 0.0, 0.0)],
                GraphError::BadArc(id(1), id(2)),
            ),
        ];
        for (nodes, arcs, expected) in cases {
            assert_eq!(GraphMap::new(nodes, arcs), Err(expected));
        }
    }

    #[test]
    fn arc_nearest_heading_picks_the_closest_map_direction() {
        let map = square();
        let arc = map.arc_nearest_heading(id(1), 1.2).unwrap();
        assert_eq!(arc.to, id(2));
        let arc = map.arc_nearest_heading(id(1), 3.0).unwrap();
        assert_eq!(arc.to, id(4));
        assert_eq!(map.arc_nearest_heading(id(9), 0.0), None);
    }

    #[test]
    fn nearest_node_measures_straight_line_distance() {
        let map = square();
        assert_eq!(map.nearest_node(Point2::new(90.0, 20.0)), Some(id(3)));
        assert_eq!(map.nearest_node(Point2::new(-5.0, 95.0)), Some(id(1)));
    }

    /// A random graph on a 4×4 lattice of landmarks 100 cm apart, as a list of lattice edges.
    fn lattice_graph(edges: &[bool]) -> GraphMap {
        let nodes: Vec<Node> = (0..16u8)
            .map(|i| node(i, f64::from(i % 4) * 100.0, f64::from(i / 4) * 100.0))
            .collect();
        let mut arcs = Vec::new();
        let mut k = 0;
        for i in 0..16u8 {
            if i % 4 < 3 {
                if edges[k] {
                    arcs.push(arc(i, i + 1, PI / 2.0, 100.0));
                }
                k += 1;
            }
            if i / 4 < 3 {
                if edges[k] {
                    arcs.push(arc(i, i + 4, 0.0, 100.0));
                }
                k += 1;
            }
        }
        GraphMap::new(nodes, arcs).unwrap()
    }

    proptest! {
        #[test]
        fn a_shortest_path_is_a_path_between_its_ends_and_as_long_both_ways(
            edges in proptest::collection::vec(any::<bool>(), 24),
            from in 0u8..16,
            to in 0u8..16,
        ) {
            let map = lattice_graph(&edges);
            let there = map.shortest_path(id(from), id(to));
            let back = map.shortest_path(id(to), id(from));
            prop_assert_eq!(there.is_some(), back.is_some());
            if let (Some(there), Some(back)) = (there, back) {
                prop_assert!(map.is_path(&there));
                prop_assert_eq!(there[0], id(from));
                prop_assert_eq!(*there.last().unwrap(), id(to));
                let length = map.path_length(&there).unwrap();
                prop_assert!((length - map.path_length(&back).unwrap()).abs() < 1e-9);
                // On a lattice no walk is shorter than the Manhattan distance.
                let manhattan = (i32::from(from % 4) - i32::from(to % 4)).abs()
                    + (i32::from(from / 4) - i32::from(to / 4)).abs();
                prop_assert!(length >= f64::from(manhattan) * 100.0 - 1e-9);
            }
        }

        #[test]
        fn rotating_turns_every_bearing_and_keeps_everything_else(
            edges in proptest::collection::vec(any::<bool>(), 24),
            rotation in -7.0f64..7.0,
        ) {
            let map = lattice_graph(&edges);
            let rotated = map.rotated(rotation);
            prop_assert_eq!(rotated.nodes(), map.nodes());
            prop_assert_eq!(rotated.arcs().len(), map.arcs().len());
            for (a, b) in map.arcs().iter().zip(rotated.arcs()) {
                prop_assert_eq!((a.from, a.to, a.length_cm), (b.from, b.to, b.length_cm));
                let turned = angle_difference(a.heading_rad, b.heading_rad);
                prop_assert!(angle_difference(rotation, turned).abs() < 1e-9);
                prop_assert!((-PI..PI).contains(&b.heading_rad));
            }
            let back = rotated.rotated(-rotation);
            for (a, b) in map.arcs().iter().zip(back.arcs()) {
                prop_assert!(angle_difference(a.heading_rad, b.heading_rad).abs() < 1e-9);
            }
        }
    }
}
