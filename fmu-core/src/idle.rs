//! A model that does no work: [`Idle<M>`] has the variables, description and capabilities of
//! `M`, so a master makes exactly the calls it makes for `M`, but its outputs stay at their
//! start values and its steps compute nothing. An FMU crate exports it in place of its model
//! under its `idle` feature, to measure a master's floor: the cost of the loop itself
//! (`scripts/bench-closed-loop`). Never shipped.

use std::marker::PhantomData;

use crate::model::{Model, ModelError, ModelInfo, StepError, StepReport};
use fmu_decl::state::StateVisitor;

pub struct Idle<M>(PhantomData<M>);

impl<M> Clone for Idle<M> {
    fn clone(&self) -> Self {
        Idle(PhantomData)
    }
}

impl<M: Model> Model for Idle<M> {
    type Vars = M::Vars;
    const STATE_VERSION: u32 = M::STATE_VERSION;

    fn info() -> &'static ModelInfo {
        M::info()
    }

    fn configure(_: &Self::Vars, _: f64) -> Result<Self, ModelError> {
        Ok(Idle(PhantomData))
    }

    fn calculate(&mut self, _: &mut Self::Vars) {}

    fn do_step(&mut self, _: &Self::Vars, _: f64, _: f64) -> Result<StepReport, StepError> {
        Ok(StepReport::default())
    }

    fn health(&self) -> Result<(), String> {
        Ok(())
    }

    fn visit_state(&mut self, _: &mut dyn StateVisitor) {}
}
