//! The control law of eqs. (8)/(11), `u_i = -Σ_{j ∈ N_i} w_ij(z) (z_i - z_j)`, that is
//! `u = -(L_W(z) ⊗ I₂) z` with the csch² weights of eq. (12), evaluated edge by edge in
//! O(N + M) without forming the Laplacian, then turned into wheel commands by the
//! linearization of eq. (4) and saturated.
//!
//! [`control`] is a pure function of the current poses: the simulator and a ROS 2 bridge
//! call the same code. [`Controller`] is the reusable, allocation-free form used in the
//! simulator's loop; `control` is a thin wrapper around it.
//!
//! The step runs in two passes: the edge pass computes each edge's weight and
//! `f_e = w_e (z_i - z_j)` into a buffer, the robot pass sums for each robot `r` the
//! `∓f_e` of its incident edges in edge order (`-` when `r` is the edge's first end).
//! That is the order of a serial scatter `u_i -= f_e, u_j += f_e` over the edges, and
//! it does not depend on how the passes are split: with [`Controller::set_threads`] the
//! edge pass is cut into edge ranges and the robot pass into robot ranges, on scoped std
//! threads, and the result is bit for bit the same for any thread count.
//!
//! **Robots that share no edge.** The barrier of eq. (12) lives on the edges, so on a
//! graph that is not complete two robots without an edge between them could drive into
//! each other (a study of minimally rigid graphs found such collisions in most runs).
//! Every such pair closer than [`NON_NEIGHBOUR_REACH`] `δ` therefore gets the repulsive
//! part of the same law, `w = α min(0, 1 - (1/k_a) csch²((d - δ)/k_a))`, with `k_a` the
//! gain whose equilibrium distance (eq. 16) is that reach, so the term fades to zero
//! continuously there and never attracts. It is symmetric (the centroid of the points B
//! still stays put), found in O(N) by a hashed cell grid, and absent on complete graphs,
//! where every pair is an edge: the paper's law is unchanged there.

use crate::edge::{gain_for_distance, weight_inv_k};
use crate::error::{require_finite, require_positive, Error, Result};
use crate::formation::Formation;
use crate::pairs::PairGrid;
use std::sync::atomic::{AtomicUsize, Ordering};
use crate::reference::ReferencePath;
use crate::robot::{heading, point_b, RobotParams};

/// Commands for all robots at one instant, with what a user needs to trust them.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Command {
    /// Linear speed `v_i` per robot (m/s), after saturation.
    pub v: Vec<f64>,
    /// Angular speed `w_i` per robot (rad/s), after saturation.
    pub w: Vec<f64>,
    /// Whether a limit changed robot `i`'s command.
    pub saturated: Vec<bool>,
    /// Desired velocity `u_i` of point B (eq. 11) before linearization and saturation.
    pub u: Vec<[f64; 2]>,
    /// Edge weights `w_ij` of eq. (12), one per edge in graph order.
    pub weights: Vec<f64>,
    /// How many weights hit the repulsion cap ([`crate::edge::REPULSION_CAP`]): of the
    /// edges and of the repulsion between robots without an edge.
    pub clamped: usize,
}

impl Command {
    /// Sizes every buffer for `n` robots and `m` edges (no allocation when already sized).
    fn resize(&mut self, n: usize, m: usize) {
        self.v.resize(n, 0.0);
        self.w.resize(n, 0.0);
        self.saturated.resize(n, false);
        self.u.resize(n, [0.0; 2]);
        self.weights.resize(m, 0.0);
    }
}

/// Edges from which a controller set to several threads splits its step over them;
/// below, spawning would cost more than it saves and the step stays on the caller's thread.
pub const PARALLEL_MIN_EDGES: usize = 20_000;

/// One edge's data, laid out contiguously for the edge pass.
#[derive(Debug, Clone, Copy)]
struct EdgeTerm {
    i: u32,
    j: u32,
    /// `1/k_ij`, so that the weight of eq. (12) takes one division.
    inv_k: f64,
    alpha: f64,
}

/// Robots without an edge between them repel once closer than this many times `δ`.
pub const NON_NEIGHBOUR_REACH: f64 = 2.0;

/// Repulsion between robots that share no edge (see the module docs).
#[derive(Debug, Clone)]
struct Avoidance {
    /// Distance below which the repulsion acts, `NON_NEIGHBOUR_REACH δ`.
    reach: f64,
    /// `1/k_a`, with `d(k_a) = reach`.
    inv_k: f64,
    /// Mean `α` of the formation's edges.
    alpha: f64,
    /// Per robot, its neighbours in increasing order, at the incidence offsets.
    neighbours: Vec<u32>,
    grid: PairGrid,
}

impl Avoidance {
    fn new(formation: &Formation, offsets: &[usize]) -> Result<Option<Self>> {
        let graph = formation.graph();
        let n = graph.n();
        if graph.m() == n * (n - 1) / 2 {
            return Ok(None);
        }
        let delta = formation.delta();
        let reach = NON_NEIGHBOUR_REACH * delta;
        let mut neighbours = vec![0u32; offsets[n]];
        let mut fill = offsets[..n].to_vec();
        for &(i, j) in graph.edges() {
            for (a, b) in [(i, j), (j, i)] {
                neighbours[fill[a]] = b as u32;
                fill[a] += 1;
            }
        }
        for r in 0..n {
            neighbours[offsets[r]..offsets[r + 1]].sort_unstable();
        }
        let alpha = formation.alpha().iter().sum::<f64>() / graph.m() as f64;
        Ok(Some(Avoidance { reach, inv_k: 1.0 / gain_for_distance(reach, delta)?, alpha, neighbours, grid: PairGrid::new(n) }))
    }

    /// Adds the repulsion of every close pair without an edge to `u`; returns how many
    /// of their weights hit the repulsion cap.
    fn apply(&mut self, offsets: &[usize], z: &[[f64; 2]], delta: f64, u: &mut [[f64; 2]]) -> usize {
        let Avoidance { reach, inv_k, alpha, neighbours, grid } = self;
        let mut clamped = 0;
        grid.each_pair_below(z, *reach, |d, i, j| {
            if neighbours[offsets[i]..offsets[i + 1]].binary_search(&(j as u32)).is_ok() {
                return;
            }
            let w = weight_inv_k(d, *inv_k, *alpha, delta);
            clamped += usize::from(w.clamped);
            let w = w.value.min(0.0);
            let f = [w * (z[i][0] - z[j][0]), w * (z[i][1] - z[j][1])];
            u[i] = [u[i][0] - f[0], u[i][1] - f[1]];
            u[j] = [u[j][0] + f[0], u[j][1] + f[1]];
        });
        clamped
    }
}

/// Flag of an [`Controller::incidence`] entry whose robot is the edge's first end `i`.
const FIRST_END: u32 = 1;

/// The control law for one formation, gain set and robot model, with its workspace.
///
/// Built once (validating the gains and parameters), then evaluated any number of times
/// without allocating.
#[derive(Debug, Clone)]
pub struct Controller {
    edges: Vec<EdgeTerm>,
    /// Robot `r`'s incident edges are `incidence[offsets[r]..offsets[r + 1]]`.
    offsets: Vec<usize>,
    /// Per robot, its incident edges in increasing edge order, each as `e << 1`, or
    /// `e << 1 | FIRST_END` when the robot is the edge's first end.
    incidence: Vec<u32>,
    /// `f_e = w_e (z_i - z_j)` per edge: the edge pass's output, the robot pass's input.
    forces: Vec<[f64; 2]>,
    /// Threads a step may use (see [`Controller::set_threads`]).
    threads: usize,
    delta: f64,
    params: RobotParams,
    /// `[cos θ_i, sin θ_i]` of the poses last loaded.
    trig: Vec<[f64; 2]>,
    /// Points B (eq. 2) of the poses last loaded.
    z: Vec<[f64; 2]>,
    /// Optional centroid reference (see [`crate::reference`]).
    reference: Option<ReferencePath>,
    /// Repulsion between robots without an edge; `None` on complete graphs.
    avoidance: Option<Avoidance>,
}

impl Controller {
    /// Checks `gains` (one finite `k > 0` per edge, field `gains[e]`) and `params`.
    pub fn new(formation: &Formation, gains: &[f64], params: &RobotParams) -> Result<Self> {
        params.validate()?;
        let graph = formation.graph();
        if gains.len() != graph.m() {
            return Err(Error::invalid("gains", format!("need one gain per edge ({}), got {}", graph.m(), gains.len())));
        }
        if u32::try_from(graph.n()).is_err() {
            return Err(Error::invalid("graph.n", format!("at most {} robots, got {}", u32::MAX, graph.n())));
        }
        if graph.m() > (u32::MAX >> 1) as usize {
            return Err(Error::invalid("graph.m", format!("at most {} edges, got {}", u32::MAX >> 1, graph.m())));
        }
        let n = graph.n();
        let mut edges = Vec::with_capacity(graph.m());
        let mut offsets = vec![0usize; n + 1];
        for (e, (&(i, j), (&k, &alpha))) in graph.edges().iter().zip(gains.iter().zip(formation.alpha())).enumerate() {
            if !(k.is_finite() && k > 0.0) {
                require_positive(&format!("gains[{e}]"), k)?;
            }
            // Indices fit: n <= u32::MAX was checked above.
            edges.push(EdgeTerm { i: i as u32, j: j as u32, inv_k: 1.0 / k, alpha });
            offsets[i + 1] += 1;
            offsets[j + 1] += 1;
        }
        for r in 0..n {
            offsets[r + 1] += offsets[r];
        }
        // Filling in edge order keeps each robot's list sorted by edge index.
        let mut fill = offsets.clone();
        let mut incidence = vec![0u32; 2 * edges.len()];
        for (e, edge) in edges.iter().enumerate() {
            // e << 1 fits: m <= u32::MAX >> 1 was checked above.
            let tag = (e as u32) << 1;
            for (r, flag) in [(edge.i, FIRST_END), (edge.j, 0)] {
                incidence[fill[r as usize]] = tag | flag;
                fill[r as usize] += 1;
            }
        }
        let avoidance = Avoidance::new(formation, &offsets)?;
        Ok(Controller {
            avoidance,
            forces: vec![[0.0; 2]; edges.len()],
            edges,
            offsets,
            incidence,
            threads: 1,
            delta: formation.delta(),
            params: *params,
            trig: vec![[1.0, 0.0]; n],
            z: vec![[0.0; 2]; n],
            reference: None,
        })
    }

    /// Adds to every robot's input the centroid term `r'(t) + κ (r(t) - c(z))` of
    /// `reference` (see [`crate::reference`]); `None` removes it.
    pub fn set_reference(&mut self, reference: Option<ReferencePath>) {
        self.reference = reference;
    }

    /// Lets a step use up to `threads` threads (default 1) when the graph has at least
    /// [`PARALLEL_MIN_EDGES`] edges. The commands are bit for bit the same for every
    /// thread count. A step on several threads spawns them (`std::thread::scope`), which
    /// pays off only for large graphs; simulations run inside a batch, which already uses
    /// every core, should keep 1. Fails with [`Error::InvalidInput`] for 0.
    pub fn set_threads(&mut self, threads: usize) -> Result<()> {
        if threads == 0 {
            return Err(Error::invalid("threads", "must be >= 1, got 0"));
        }
        self.threads = threads;
        Ok(())
    }

    /// Number of robots N.
    pub fn n(&self) -> usize {
        self.z.len()
    }

    /// The robot parameters in use.
    pub fn params(&self) -> &RobotParams {
        &self.params
    }

    /// Commands for `poses` (N x `[x, y, θ]`) at time `t` (s; it only matters with a
    /// reference), written into `out` (resized if needed). Bad poses give
    /// [`Error::InvalidInput`] naming `poses[i][c]`.
    pub fn compute(&mut self, poses: &[[f64; 3]], t: f64, out: &mut Command) -> Result<()> {
        if poses.len() != self.n() {
            return Err(Error::invalid("poses", format!("need one pose per robot ({}), got {}", self.n(), poses.len())));
        }
        // Name the field only on failure: formatting it for every value would allocate.
        if let Some(i) = poses.iter().position(|p| !p.iter().all(|x| x.is_finite())) {
            for (c, &x) in poses[i].iter().enumerate() {
                require_finite(&format!("poses[{i}][{c}]"), x)?;
            }
        }
        self.load(poses);
        self.command_into(t, out)
    }

    /// Stores the headings and the points B (eq. 2) of `poses` (finite, length N).
    pub(crate) fn load(&mut self, poses: &[[f64; 3]]) {
        let b = self.params.b;
        for ((p, trig), z) in poses.iter().zip(&mut self.trig).zip(&mut self.z) {
            *trig = heading(*p);
            *z = point_b(*p, *trig, b);
        }
    }

    /// `[cos θ_i, sin θ_i]` of the poses last loaded.
    pub(crate) fn trig(&self) -> &[[f64; 2]] {
        &self.trig
    }

    /// Points B of the poses last loaded.
    pub(crate) fn points_b(&self) -> &[[f64; 2]] {
        &self.z
    }

    /// Eq. (11) edge by edge for the loaded poses, plus the reference term at time `t` if
    /// any, then eq. (4) and saturation per robot. Fails with [`Error::Numerical`]
    /// (context `control`) if a command is not finite.
    pub(crate) fn command_into(&mut self, t: f64, out: &mut Command) -> Result<()> {
        let (n, m) = (self.n(), self.edges.len());
        out.resize(n, m);
        let threads = if m >= PARALLEL_MIN_EDGES { self.threads.min(n) } else { 1 };
        let Controller { edges, offsets, incidence, forces, z, delta, .. } = self;
        let (edges, offsets, incidence, z, delta) = (&edges[..], &offsets[..], &incidence[..], &z[..], *delta);
        let clamped = if threads == 1 {
            let clamped = edge_pass(edges, z, delta, &mut out.weights, forces);
            robot_pass(offsets, incidence, forces, &mut out.u);
            clamped
        } else {
            let clamped = AtomicUsize::new(0);
            let chunk = m.div_ceil(threads);
            std::thread::scope(|scope| {
                let mut parts = edges.chunks(chunk).zip(out.weights.chunks_mut(chunk)).zip(forces.chunks_mut(chunk));
                let own = parts.next();
                for ((edges, weights), forces) in parts {
                    let clamped = &clamped;
                    scope.spawn(move || clamped.fetch_add(edge_pass(edges, z, delta, weights, forces), Ordering::Relaxed));
                }
                if let Some(((edges, weights), forces)) = own {
                    clamped.fetch_add(edge_pass(edges, z, delta, weights, forces), Ordering::Relaxed);
                }
            });
            let forces = &forces[..];
            std::thread::scope(|scope| {
                // Robot ranges with about equal numbers of incident edges.
                let total = incidence.len();
                let (mut rest, mut first) = (&mut out.u[..], 0);
                for part in 1..=threads {
                    let end = if part == threads {
                        n
                    } else {
                        offsets[..n].partition_point(|&o| o < part * total / threads).max(first)
                    };
                    let (u, tail) = rest.split_at_mut(end - first);
                    let offsets = &offsets[first..=end];
                    if part == threads {
                        robot_pass(offsets, incidence, forces, u);
                    } else {
                        scope.spawn(move || robot_pass(offsets, incidence, forces, u));
                    }
                    (rest, first) = (tail, end);
                }
            });
            clamped.into_inner()
        };
        out.clamped = clamped;
        if let Some(avoidance) = &mut self.avoidance {
            out.clamped += avoidance.apply(&self.offsets, &self.z, self.delta, &mut out.u);
        }
        if let Some(reference) = &self.reference {
            let (r, r_dot) = reference.at(t);
            let c = centroid(&self.z);
            let kappa = reference.gain();
            let pull = [r_dot[0] + kappa * (r[0] - c[0]), r_dot[1] + kappa * (r[1] - c[1])];
            for u in &mut out.u {
                u[0] += pull[0];
                u[1] += pull[1];
            }
        }
        for (r, (&trig, &u)) in self.trig.iter().zip(&out.u).enumerate() {
            let wheel = self.params.command(trig, u);
            if !(wheel.v.is_finite() && wheel.w.is_finite()) {
                return Err(Error::numerical(
                    "control",
                    format!("command of robot {r} is not finite (u = {u:?}, v = {}, w = {})", wheel.v, wheel.w),
                ));
            }
            out.v[r] = wheel.v;
            out.w[r] = wheel.w;
            out.saturated[r] = wheel.saturated;
        }
        Ok(())
    }
}

/// Edges the edge pass takes at a time: their differences `z_i - z_j` stay in L1.
const BLOCK: usize = 128;

/// The edge pass over a run of edges: the weight `w_e` of eq. (12) into `weights` and
/// `f_e = w_e (z_i - z_j)`, the edge's term of eq. (8), into `forces`. Returns how many
/// weights hit the repulsion cap.
///
/// Per block of [`BLOCK`] edges, a first loop gathers the differences `z_i - z_j`; the
/// second, branch-free and over contiguous data, evaluates the weights in SIMD lanes.
fn edge_pass(edges: &[EdgeTerm], z: &[[f64; 2]], delta: f64, weights: &mut [f64], forces: &mut [[f64; 2]]) -> usize {
    let mut clamped = 0;
    let mut diff = [[0.0f64; 2]; BLOCK];
    for ((edges, weights), forces) in edges.chunks(BLOCK).zip(weights.chunks_mut(BLOCK)).zip(forces.chunks_mut(BLOCK)) {
        for (edge, d) in edges.iter().zip(&mut diff) {
            let (zi, zj) = (z[edge.i as usize], z[edge.j as usize]);
            *d = [zi[0] - zj[0], zi[1] - zj[1]];
        }
        for (((edge, d), w_out), f_out) in edges.iter().zip(&diff).zip(weights.iter_mut()).zip(forces.iter_mut()) {
            let w = weight_inv_k((d[0] * d[0] + d[1] * d[1]).sqrt(), edge.inv_k, edge.alpha, delta);
            clamped += usize::from(w.clamped);
            *w_out = w.value;
            *f_out = [w.value * d[0], w.value * d[1]];
        }
    }
    clamped
}

/// The robot pass for a run of robots: `u_r = Σ ∓f_e` over robot `r`'s incident edges
/// in edge order (eqs. 8/11: the edge's first end `i` gets `-f_e`, its second end `j`
/// gets `+f_e`). `offsets` holds the `u.len() + 1` bounds of these robots' lists.
fn robot_pass(offsets: &[usize], incidence: &[u32], forces: &[[f64; 2]], u: &mut [[f64; 2]]) {
    for (u_r, bounds) in u.iter_mut().zip(offsets.windows(2)) {
        let mut acc = [0.0f64; 2];
        for &entry in &incidence[bounds[0]..bounds[1]] {
            // `acc - f` is `acc + (-f)` bit for bit: flip f's sign bits, branch-free.
            let sign = u64::from(entry & FIRST_END) << 63;
            let f = forces[(entry >> 1) as usize];
            acc[0] += f64::from_bits(f[0].to_bits() ^ sign);
            acc[1] += f64::from_bits(f[1].to_bits() ^ sign);
        }
        *u_r = acc;
    }
}

/// Mean of the points `z`.
pub fn centroid(z: &[[f64; 2]]) -> [f64; 2] {
    let n = z.len().max(1) as f64;
    let s = z.iter().fold([0.0; 2], |s, p| [s[0] + p[0], s[1] + p[1]]);
    [s[0] / n, s[1] / n]
}

/// Wheel commands for the current `poses` (N x `[x, y, θ]`, eqs. 2, 4, 11, 12): the
/// pure function shared by the simulator and a real-robot bridge.
///
/// `gains` holds one `k_ij > 0` per edge of `formation`, in graph order.
pub fn control(poses: &[[f64; 3]], formation: &Formation, gains: &[f64], params: &RobotParams) -> Result<Command> {
    let mut controller = Controller::new(formation, gains, params)?;
    let mut out = Command::default();
    controller.compute(poses, 0.0, &mut out)?;
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::graph::Graph;
    use crate::robot::Saturation;
    use crate::tune::exact::tune_exact;
    use nalgebra::{DVector, Point2};

    fn triangle() -> Formation {
        let h = vec![Point2::new(0.0, 0.0), Point2::new(1.0, 0.0), Point2::new(1.0, 2.0)];
        Formation::new(h, Graph::complete(3).unwrap(), 0.15, &[0.05]).unwrap()
    }

    #[test]
    fn robots_without_an_edge_repel_only_within_reach() {
        // A path 0-1-2-3 bent so that robots 0 and 3 (no edge) can come close.
        let h = vec![Point2::new(0.0, 0.0), Point2::new(1.0, 0.0), Point2::new(1.0, 1.0), Point2::new(0.0, 1.0)];
        let f = Formation::new(h, Graph::path(4).unwrap(), 0.15, &[0.05]).unwrap();
        let k = tune_exact(&f).unwrap().k;
        let params = RobotParams { saturation: Saturation::Off, ..RobotParams::default() };
        let u_with = |gap: f64| {
            // Axles placed so that the points B (b ahead, heading 0) sit where wanted.
            let z = [[0.0, 0.0], [1.0, 0.0], [1.0, gap + 0.2], [0.0, gap]];
            let poses: Vec<[f64; 3]> = z.iter().map(|p| [p[0] - 0.08, p[1], 0.0]).collect();
            control(&poses, &f, &k, &params).unwrap().u
        };
        let edges_only = |gap: f64| {
            // The same edge terms, summed by hand from the public weight.
            let z = [[0.0, 0.0], [1.0, 0.0], [1.0, gap + 0.2], [0.0, gap]];
            let mut u = [[0.0; 2]; 4];
            for (e, &(i, j)) in f.graph().edges().iter().enumerate() {
                let d = [z[i][0] - z[j][0], z[i][1] - z[j][1]];
                let w = crate::edge::weight(d[0].hypot(d[1]), k[e], 0.05, 0.15).value;
                u[i] = [u[i][0] - w * d[0], u[i][1] - w * d[1]];
                u[j] = [u[j][0] + w * d[0], u[j][1] + w * d[1]];
            }
            u
        };
        // Beyond the reach 2 delta = 0.3 m: only the edges act.
        for (a, b) in u_with(0.31).iter().zip(edges_only(0.31)) {
            assert!((a[0] - b[0]).abs() < 1e-12 && (a[1] - b[1]).abs() < 1e-12);
        }
        // Within it, robots 0 and 3 are pushed apart along their line (here y), equally.
        let (near, alone) = (u_with(0.2), edges_only(0.2));
        let push0 = near[0][1] - alone[0][1];
        let push3 = near[3][1] - alone[3][1];
        assert!(push0 < 0.0 && push3 > 0.0 && (push0 + push3).abs() < 1e-12, "{push0} {push3}");
        assert!((near[1][1] - alone[1][1]).abs() < 1e-12 && (near[2][1] - alone[2][1]).abs() < 1e-12);
    }

    #[test]
    fn u_equals_minus_weighted_laplacian_times_z() {
        let h: Vec<Point2<f64>> = (0..5).map(|i| Point2::new(i as f64, (i * i) as f64 * 0.3)).collect();
        let graph = Graph::new(5, vec![(0, 1), (2, 1), (3, 2), (4, 0), (1, 3), (4, 2)]).unwrap();
        let f = Formation::new(h, graph, 0.1, &[0.05, 0.1, 0.2, 0.05, 0.3, 0.07]).unwrap();
        let k = [1.0, 0.5, 2.0, 0.8, 3.0, 1.5];
        let poses: Vec<[f64; 3]> = (0..5).map(|i| [0.3 * i as f64, -0.2 * (i % 3) as f64, 0.5 * i as f64]).collect();
        let params = RobotParams { saturation: Saturation::Off, ..Default::default() };
        let cmd = control(&poses, &f, &k, &params).unwrap();
        // Independent route: the dense weighted Laplacian of eq. (10) from the graph module.
        let lw = f.graph().weighted_laplacian(&cmd.weights).unwrap();
        for axis in 0..2 {
            let z = DVector::from_iterator(5, poses.iter().map(|p| p[axis] + 0.08 * if axis == 0 { p[2].cos() } else { p[2].sin() }));
            let u = -(&lw * z);
            for i in 0..5 {
                assert!((u[i] - cmd.u[i][axis]).abs() < 1e-14, "robot {i} axis {axis}");
            }
        }
        for (e, &(i, j)) in f.graph().edges().iter().enumerate() {
            let zi = [poses[i][0] + 0.08 * poses[i][2].cos(), poses[i][1] + 0.08 * poses[i][2].sin()];
            let zj = [poses[j][0] + 0.08 * poses[j][2].cos(), poses[j][1] + 0.08 * poses[j][2].sin()];
            let d = (zi[0] - zj[0]).hypot(zi[1] - zj[1]);
            let s = ((d - 0.1) / k[e]).sinh();
            let expected = f.alpha()[e] * (1.0 - 1.0 / (k[e] * s * s));
            assert!((cmd.weights[e] - expected).abs() < 1e-12 * expected.abs().max(1.0), "edge {e}");
        }
    }

    #[test]
    fn commands_vanish_on_the_formation() {
        let f = triangle();
        let k = tune_exact(&f).unwrap().k;
        // Points B exactly on the biases, rotated by 0.3 rad: every weight is ~0.
        let (c, s) = (0.3f64.cos(), 0.3f64.sin());
        let poses: Vec<[f64; 3]> = f
            .biases()
            .iter()
            .enumerate()
            .map(|(i, h)| {
                let th = i as f64;
                [c * h.x - s * h.y - 0.08 * th.cos(), s * h.x + c * h.y - 0.08 * th.sin(), th]
            })
            .collect();
        let cmd = control(&poses, &f, &k, &RobotParams::default()).unwrap();
        assert!(cmd.weights.iter().all(|w| w.abs() < 1e-12), "{:?}", cmd.weights);
        assert!(cmd.v.iter().chain(&cmd.w).all(|x| x.abs() < 1e-11));
        assert_eq!(cmd.clamped, 0);
    }

    #[test]
    fn bad_inputs_are_named() {
        let f = triangle();
        let p = RobotParams::default();
        let poses = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 2.0, 0.0]];
        let err = |poses: &[[f64; 3]], k: &[f64], p: &RobotParams| control(poses, &f, k, p).unwrap_err().to_string();
        assert!(err(&poses, &[1.0, 1.0], &p).starts_with("gains: need one gain per edge (3), got 2"));
        assert!(err(&poses, &[1.0, -1.0, 1.0], &p).starts_with("gains[1]: must be > 0"));
        assert!(err(&poses[..2], &[1.0; 3], &p).starts_with("poses: need one pose per robot (3), got 2"));
        let mut nan = poses;
        nan[2][2] = f64::NAN;
        assert!(err(&nan, &[1.0; 3], &p).starts_with("poses[2][2]: must be a finite number"));
        let bad_b = RobotParams { b: -0.1, ..p };
        assert!(err(&poses, &[1.0; 3], &bad_b).starts_with("robots.b"));
    }

    #[test]
    fn clamped_weights_are_counted_and_stay_finite() {
        let f = triangle();
        // Robots 0 and 1 with coincident points B: inside the barrier.
        let poses = [[0.0, 0.0, 0.0], [0.16, 0.0, std::f64::consts::PI], [1.0, 2.0, 0.0]];
        let cmd = control(&poses, &f, &[1.0, 1.0, 1.0], &RobotParams::default()).unwrap();
        assert_eq!(cmd.clamped, 1);
        assert!(cmd.v.iter().chain(&cmd.w).all(|x| x.is_finite()));
    }

    #[test]
    fn overflowing_commands_are_a_numerical_error() {
        let h = vec![Point2::new(0.0, 0.0), Point2::new(1.0, 0.0)];
        let f = Formation::new(h, Graph::complete(2).unwrap(), 0.1, &[1e308]).unwrap();
        // The weight (about -580 α) overflows to -inf.
        let poses = [[0.0, 0.0, 0.0], [0.1, 0.1, 0.0]];
        let p = RobotParams { saturation: Saturation::Off, ..Default::default() };
        match control(&poses, &f, &[1.0], &p) {
            Err(Error::Numerical { context, .. }) => assert_eq!(context, "control"),
            other => panic!("{other:?}"),
        }
    }
}
