#include "common/plant/mode_machine.h"

#include "common/cueing/cueing.h"

namespace stewart {

const char* ToString(PlatformMode mode) {
  switch (mode) {
    case PlatformMode::kPowerUp:
      return "power-up";
    case PlatformMode::kIdle:
      return "idle";
    case PlatformMode::kEngaging:
      return "engaging";
    case PlatformMode::kEngaged:
      return "engaged";
    case PlatformMode::kParking:
      return "parking";
    case PlatformMode::kFault:
      return "fault";
    case PlatformMode::kEStop:
      return "e-stop";
  }
  return "unknown";
}

ModeMachineState InitialModeState(const ModeParams& params) {
  ModeMachineState s;
  if (params.start_engaged) s.mode = PlatformMode::kEngaged;
  return s;
}

namespace {

bool Settled(const ModeParams& p, const ModeInputs& in) {
  return (in.pose - p.park_pose).cwiseAbs().maxCoeff() <= p.settle_position &&
         in.pose_dot.cwiseAbs().maxCoeff() <= p.settle_velocity;
}

void Enter(ModeMachineState* s, PlatformMode mode, const ModeInputs& in, ModeOutputs* out) {
  s->mode = mode;
  s->mode_since = in.t;
  s->local_from = in.pose;
  out->changed = true;
}

void Fault(ModeMachineState* s, std::uint32_t bits, const ModeInputs& in, ModeOutputs* out) {
  s->faults |= bits;
  if (s->mode != PlatformMode::kFault) Enter(s, PlatformMode::kFault, in, out);
  out->changed = true;
}

bool Remote(PlatformMode m) {
  return m == PlatformMode::kEngaging || m == PlatformMode::kEngaged || m == PlatformMode::kParking;
}

}  // namespace

ModeOutputs StepModeMachine(const ModeParams& p, const ModeInputs& in, ModeMachineState* s) {
  ModeOutputs out;
  if (!in.sensing_ok) {
    // Without a pose no law can run: brakes, and a latched fault.
    if ((s->faults & kFaultForwardKinematics) == 0 || s->mode != PlatformMode::kFault) {
      Fault(s, kFaultForwardKinematics, in, &out);
    }
    out.source = ForceSource::kBrakes;
    return out;
  }
  if (in.command_received) s->command_seen = true;

  if (in.request == ModeRequest::kEStop && s->mode != PlatformMode::kEStop) {
    s->faults |= kFaultEStop;
    s->local_parking = false;
    Enter(s, PlatformMode::kEStop, in, &out);
  }

  switch (s->mode) {
    case PlatformMode::kPowerUp:
      Enter(s, PlatformMode::kIdle, in, &out);
      break;
    case PlatformMode::kIdle:
      if (in.request == ModeRequest::kEngage) {
        s->command_seen = false;
        Enter(s, PlatformMode::kEngaging, in, &out);
      }
      break;
    case PlatformMode::kEngaging:
      if (in.t - s->mode_since >= p.engage_duration) Enter(s, PlatformMode::kEngaged, in, &out);
      [[fallthrough]];
    case PlatformMode::kEngaged:
      if (in.request == ModeRequest::kPark) {
        s->local_parking = false;
        Enter(s, PlatformMode::kParking, in, &out);
      }
      break;
    case PlatformMode::kParking:
      if (in.t - s->mode_since >= (s->local_parking ? p.fallback_duration : p.park_duration) &&
          Settled(p, in)) {
        s->local_parking = false;
        Enter(s, PlatformMode::kIdle, in, &out);
      }
      break;
    case PlatformMode::kFault:
      if (in.request == ModeRequest::kReset && in.t - s->mode_since >= p.fallback_duration &&
          Settled(p, in)) {
        s->faults = 0;
        Enter(s, PlatformMode::kIdle, in, &out);
      }
      break;
    case PlatformMode::kEStop:
      if (in.request == ModeRequest::kReset) {
        s->faults &= ~static_cast<std::uint32_t>(kFaultEStop);
        s->local_parking = true;
        Enter(s, PlatformMode::kParking, in, &out);
      }
      break;
  }

  // Command supervision while the controller is in charge.
  if (Remote(s->mode) && !(s->mode == PlatformMode::kParking && s->local_parking)) {
    if (in.command_bad) {
      Fault(s, kFaultBadCommand, in, &out);
    } else if (!s->command_seen) {
      if (in.t - s->mode_since > p.startup_timeout) Fault(s, kFaultNeverStarted, in, &out);
    } else if (!in.command_fresh) {
      Fault(s, kFaultCommandTimeout, in, &out);
    }
  }

  switch (s->mode) {
    case PlatformMode::kPowerUp:
    case PlatformMode::kIdle:
      out.source = ForceSource::kBrakes;
      break;
    case PlatformMode::kEngaging:
    case PlatformMode::kEngaged:
      out.source = ForceSource::kRemote;
      break;
    case PlatformMode::kParking:
      if (s->local_parking) {
        out.source = ForceSource::kLocal;
        out.local_reference =
            BlendReferences(StillReference(s->local_from), StillReference(p.park_pose), in.t,
                            s->mode_since, p.fallback_duration);
      } else {
        out.source = ForceSource::kRemote;
      }
      break;
    case PlatformMode::kFault:
      if (in.t - s->mode_since >= p.fallback_duration && Settled(p, in)) {
        out.source = ForceSource::kBrakes;  // parked: hold the latched fault on the brakes
      } else {
        out.source = ForceSource::kLocal;
        out.local_reference =
            BlendReferences(StillReference(s->local_from), StillReference(p.park_pose), in.t,
                            s->mode_since, p.fallback_duration);
      }
      break;
    case PlatformMode::kEStop:
      out.source = ForceSource::kLocal;
      out.local_reference = StillReference(s->local_from);
      break;
  }
  return out;
}

}  // namespace stewart
