//! The pipeline as the live node's [`Core`].

use crate::config::HodynConfig;
use crate::dynamics::Model;
use crate::msgs::diagnostic_msgs::msg::DiagnosticStatus;
use crate::msgs::hodyn_msgs::msg::JointAccelerations;
use crate::msgs::hodyn_msgs::srv::{
    Evaluate_Request, Evaluate_Response, GetSegments_Request, GetSegments_Response, Reset_Request,
    Reset_Response,
};
use crate::pipeline::{Output, Pipeline};

use super::node::{Core, CoreFactory};

impl Core for Pipeline {
    fn process(&mut self, input: &JointAccelerations, out: &mut Vec<Output>) -> Result<(), String> {
        let result = Pipeline::process(self, input, out).map_err(|r| r.to_string());
        if let Some(deferred) = self.take_deferred_rejection() {
            // Rate-limited like the node's other rejection warnings.
            let n = self.counters().rejected_by(deferred.reason());
            if n <= 5 || n.is_power_of_two() {
                tracing::warn!(
                    "an earlier sample was rejected ({n} {} so far): {deferred}",
                    deferred.reason()
                );
            }
        }
        result
    }

    fn finish(&mut self, out: &mut Vec<Output>) {
        Pipeline::finish(self, out);
    }

    fn reset(&mut self, request: &Reset_Request) -> Reset_Response {
        Pipeline::reset(self, request)
    }

    fn evaluate(&self, request: &Evaluate_Request) -> Evaluate_Response {
        Pipeline::evaluate(self, request)
    }

    fn get_segments(&self, request: &GetSegments_Request) -> GetSegments_Response {
        Pipeline::get_segments(self, request)
    }

    fn diagnostic_status(&self) -> DiagnosticStatus {
        Pipeline::diagnostic_status(self)
    }

    fn set_max_gap(&mut self, max_gap_s: f64) -> Result<(), String> {
        Pipeline::set_max_gap(self, max_gap_s).map_err(|e| e.to_string())
    }

    fn reject_malformed(&mut self, message: &str) {
        Pipeline::reject_malformed(self, message);
    }

    fn set_model(&mut self, model: Model) -> Result<(), String> {
        Pipeline::set_model(self, model).map_err(|e| e.to_string())
    }
}

/// Builds the pipeline for the node.
pub fn factory() -> CoreFactory {
    Box::new(|config: &HodynConfig, model: Option<Model>| {
        Pipeline::new(config, model)
            .map(|p| Box::new(p) as Box<dyn Core>)
            .map_err(|e| e.to_string())
    })
}
