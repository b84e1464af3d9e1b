//! The world stepper's side for a planner outside the episode: the road observation without
//! a localization, the ground truth, and a velocity command (a ROS-style `cmd_vel`) in place
//! of the navigator's whole output.

use beobot_nav::dwa::{MAX_SPEED_MPS, MAX_YAW_RATE_RADPS, Velocity};
use beobot_nav::robot::velocity_to_motor;

use super::super::{ARRIVAL_RADIUS_M, STOPPED_SPEED};
use super::{GroundTruth, Phase, RoadFrame, StepOutcome, WorldStepper};
use crate::SimError;

impl WorldStepper<'_> {
    /// The road camera's observation of this step for a robot whose localization the
    /// episode does not see (a planner outside the episode, driving by
    /// [`apply_velocity`](Self::apply_velocity)): the step's record has no estimate and the
    /// summary no localization error, and the world's draws go on from its own stream.
    ///
    /// # Errors
    /// [`SimError::InvalidParameter`] out of order; [`SimError::Camera`] from the camera
    /// mode's recognizer.
    pub fn observe_road_unlocalized(&mut self) -> Result<RoadFrame, SimError> {
        self.expect(Phase::Road, "observe_road_unlocalized")?;
        self.read_road()
    }

    /// The robot's true place after [`sense`](Self::sense): its projection on the route as
    /// a topological location, its heading and its offset from the route's center line —
    /// the ground truth a planner outside the episode may be given in place of a
    /// localizer (as simulators publish a ground-truth pose). `None` before the first
    /// step's `sense` and after `apply`.
    #[must_use]
    pub fn ground_truth(&self) -> Option<GroundTruth> {
        let cur = self.current.as_ref()?;
        Some(GroundTruth {
            location: self.route.location(cur.proj.leg, cur.proj.along),
            heading_rad: cur.heading,
            lateral_m: cur.proj.lateral,
        })
    }

    /// Ends the step with a velocity from a planner outside the episode (a ROS-style
    /// `cmd_vel`), converted to the two BeoPilot commands as the navigator converts its own
    /// ([`velocity_to_motor`]; a command beyond the motors' top speed drives at it), then as
    /// [`apply`](Self::apply). Such a planner does not say it arrived, so the world decides:
    /// the robot within [`ARRIVAL_RADIUS_M`] of the route's goal and commanded to stop
    /// (both speeds under [`STOPPED_SPEED`]) ends the episode.
    ///
    /// # Errors
    /// [`SimError::InvalidParameter`] out of order or for a non-finite velocity.
    pub fn apply_velocity(&mut self, velocity: Velocity) -> Result<StepOutcome, SimError> {
        self.expect(Phase::Apply, "apply_velocity")?;
        if !(velocity.v_mps.is_finite() && velocity.w_radps.is_finite()) {
            return Err(SimError::InvalidParameter {
                name: "cmd_vel",
                reason: "a non-finite velocity",
            });
        }
        let v = Velocity::new(
            velocity.v_mps.clamp(-MAX_SPEED_MPS, MAX_SPEED_MPS),
            velocity
                .w_radps
                .clamp(-MAX_YAW_RATE_RADPS, MAX_YAW_RATE_RADPS),
        );
        let motor = velocity_to_motor(v, &self.config.navigator.caps)?;
        let arrived = self.current.as_ref().is_some_and(|c| {
            (c.here - self.goal).norm() <= ARRIVAL_RADIUS_M
                && v.v_mps.abs() < STOPPED_SPEED
                && v.w_radps.abs() < STOPPED_SPEED
        });
        self.drive(motor, v, None, arrived)
    }
}
