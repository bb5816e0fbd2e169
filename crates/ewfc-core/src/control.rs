//! The control law of eqs. (8)/(11), `u_i = -Σ_{j ∈ N_i} w_ij(z) (z_i - z_j)`, that is
//! `u = -(L_W(z) ⊗ I₂) z` with the csch² weights of eq. (12), evaluated edge by edge in
//! O(N + M) without forming the Laplacian, then turned into wheel commands by the
//! linearization of eq. (4) and saturated.
//!
//! [`control`] is a pure function of the current poses: the simulator and a ROS 2 bridge
//! call the same code. [`Controller`] is the reusable, allocation-free form used in the
//! simulator's loop; `control` is a thin wrapper around it.
//!
//! The reduction order is fixed (edges in the graph's order, robots in index order), so
//! the result is bit-for-bit reproducible.

use crate::edge::weight;
use crate::error::{require_finite, require_positive, Error, Result};
use crate::formation::Formation;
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
    /// How many of `weights` hit the repulsion cap ([`crate::edge::REPULSION_CAP`]).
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

/// One edge's data, laid out contiguously for the edge loop.
#[derive(Debug, Clone, Copy)]
struct EdgeTerm {
    i: u32,
    j: u32,
    k: f64,
    alpha: f64,
}

/// The control law for one formation, gain set and robot model, with its workspace.
///
/// Built once (validating the gains and parameters), then evaluated any number of times
/// without allocating.
#[derive(Debug, Clone)]
pub struct Controller {
    edges: Vec<EdgeTerm>,
    delta: f64,
    params: RobotParams,
    /// `[cos θ_i, sin θ_i]` of the poses last loaded.
    trig: Vec<[f64; 2]>,
    /// Points B (eq. 2) of the poses last loaded.
    z: Vec<[f64; 2]>,
    /// Optional centroid reference (see [`crate::reference`]).
    reference: Option<ReferencePath>,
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
        let mut edges = Vec::with_capacity(graph.m());
        for (e, (&(i, j), (&k, &alpha))) in graph.edges().iter().zip(gains.iter().zip(formation.alpha())).enumerate() {
            if !(k.is_finite() && k > 0.0) {
                require_positive(&format!("gains[{e}]"), k)?;
            }
            // Indices fit: n <= u32::MAX was checked above.
            edges.push(EdgeTerm { i: i as u32, j: j as u32, k, alpha });
        }
        let n = graph.n();
        Ok(Controller {
            edges,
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
    pub(crate) fn command_into(&self, t: f64, out: &mut Command) -> Result<()> {
        out.resize(self.n(), self.edges.len());
        out.u.fill([0.0; 2]);
        let mut clamped = 0;
        for (edge, w_out) in self.edges.iter().zip(&mut out.weights) {
            let (i, j) = (edge.i as usize, edge.j as usize);
            let (zi, zj) = (self.z[i], self.z[j]);
            let dx = zi[0] - zj[0];
            let dy = zi[1] - zj[1];
            let w = weight((dx * dx + dy * dy).sqrt(), edge.k, edge.alpha, self.delta);
            clamped += usize::from(w.clamped);
            *w_out = w.value;
            // u_i -= w (z_i - z_j), u_j += w (z_i - z_j): equal and opposite (eq. 8).
            let (fx, fy) = (w.value * dx, w.value * dy);
            out.u[i][0] -= fx;
            out.u[i][1] -= fy;
            out.u[j][0] += fx;
            out.u[j][1] += fy;
        }
        out.clamped = clamped;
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
