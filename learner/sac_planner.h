#pragma once
// The `sac:<checkpoint>` local planner, registered with the engine's factory. Torch-free.
namespace socnav {

// Makes MakeLocalPolicy accept "sac:<checkpoint>" (deterministic actions) through the engine's
// factory hook (engine/policy_registry.h): the engine cannot depend on learner/, and a static
// registrar in a static library would be dropped by the linker, so main() calls this once (and
// ValidateCheckpoint does, for library users). Idempotent.
void RegisterSacLocalPolicy();

}  // namespace socnav
