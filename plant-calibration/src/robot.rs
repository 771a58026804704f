//! The simulated robot in this process, behind the executor's [`Robot`] trait: the contract `plant-sim run`
//! keeps in lockstep (state k published, the command answering k applied, one period integrated; a
//! rejected command still advances the clock), without the transport.

use std::time::Duration;

use executor::run::Robot;
use plant_sim::model::PlantSettings;
use plant_sim::{Plant, PlantError};
use protocol::msg::robot::{ClockMode, Disturbance, RobotCommand, RobotInfo, RobotMode, RobotState};
use robot_model::RobotModel;

/// The plant in lockstep, in process.
pub struct InProcessRobot {
    plant: Plant,
    info: RobotInfo,
    state: RobotState,
}

impl InProcessRobot {
    /// The LWR 4+ with `settings`.
    pub fn new(settings: PlantSettings) -> Result<Self, PlantError> {
        let plant = Plant::new(RobotModel::lwr4plus(), settings)?;
        let info = plant.robot_info("lwr", ClockMode::Lockstep, 0.02);
        let state = plant.state();
        Ok(Self { plant, info, state })
    }
}

impl Robot for InProcessRobot {
    fn info(&self) -> &RobotInfo {
        &self.info
    }
    fn state(&self) -> &RobotState {
        &self.state
    }
    fn state_at_least(&mut self, seq: u64, _: Duration) -> Result<Option<&RobotState>, String> {
        Ok((self.state.seq >= seq).then_some(&self.state))
    }
    fn newest_state(&mut self, _: Duration) -> Result<Option<&RobotState>, String> {
        Ok(Some(&self.state))
    }
    fn fresh_state(&mut self, _: Duration) -> Result<Option<&RobotState>, String> {
        Ok(Some(&self.state))
    }
    fn send(&mut self, command: &RobotCommand) -> Result<(), String> {
        if command.seq == self.plant.seq() {
            // A rejected command is counted by the plant; the period still runs (lockstep).
            let _ = self.plant.apply_command(command);
            self.plant.step();
            self.plant.state_into(&mut self.state);
        }
        Ok(())
    }
    fn disturb(&mut self, disturbance: &Disturbance) -> Result<(), String> {
        self.plant.apply_disturbance(disturbance).map_err(|e| e.to_string())
    }
    fn set_mode(&mut self, mode: RobotMode) -> Result<(), String> {
        self.plant.set_mode(mode);
        self.plant.state_into(&mut self.state);
        Ok(())
    }
    fn reset(&mut self, q: &[f64]) -> Result<(), String> {
        self.plant.reset(q, None).map_err(|e| e.to_string())?;
        self.plant.state_into(&mut self.state);
        Ok(())
    }
}
