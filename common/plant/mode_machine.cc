#include "common/plant/mode_machine.h"

#include "common/trajectory/blend.h"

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

ModeRequest ModeRequestFromWire(std::int64_t value) {
  return value >= 0 && value <= static_cast<std::int64_t>(ModeRequest::kReset)
             ? static_cast<ModeRequest>(value)
             : ModeRequest::kNone;
}

ModeRequest MoreUrgent(ModeRequest a, ModeRequest b) {
  auto rank = [](ModeRequest r) {
    switch (r) {
      case ModeRequest::kEStop:
        return 4;
      case ModeRequest::kReset:
        return 3;
      case ModeRequest::kPark:
        return 2;
      case ModeRequest::kEngage:
        return 1;
      case ModeRequest::kNone:
        break;
    }
    return 0;
  };
  return rank(b) > rank(a) ? b : a;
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
  s->braked = false;
  out->changed = true;
}

void Fault(ModeMachineState* s, std::uint32_t bits, const ModeInputs& in, ModeOutputs* out) {
  s->faults |= bits;
  if (s->mode != PlatformMode::kFault) Enter(s, PlatformMode::kFault, in, out);
  out->changed = true;
}

}  // namespace

ModeOutputs StepModeMachine(const ModeParams& p, const ModeInputs& in, ModeMachineState* s) {
  ModeOutputs out;
  // Faults on which only the brakes can hold the platform: no pose, or no drives.
  constexpr std::uint32_t kBrakeFaults = kFaultForwardKinematics | kFaultDrive;
  const bool brake_latched = (s->faults & kBrakeFaults) != 0;
  if (!in.sensing_ok || !in.drives_ok) {
    // An E-STOP meanwhile is latched with them (the brakes already hold).
    const std::uint32_t bits = (in.sensing_ok ? 0u : kFaultForwardKinematics) |
                               (in.drives_ok ? 0u : kFaultDrive) |
                               (in.request == ModeRequest::kEStop ? kFaultEStop : 0u);
    if ((s->faults & bits) != bits || s->mode != PlatformMode::kFault) Fault(s, bits, in, &out);
    out.source = ForceSource::kBrakes;
    return out;
  }
  if (in.command_received) s->command_seen = true;
  // ESTOP/FAULT: once the local law has parked the platform, the brakes hold it until a reset
  // (a pose read outside the settle band afterwards does not release them).
  if ((s->mode == PlatformMode::kFault || s->mode == PlatformMode::kEStop) &&
      in.t - s->mode_since >= p.fallback_duration && Settled(p, in)) {
    s->braked = true;
  }

  if (in.request == ModeRequest::kEStop && s->mode != PlatformMode::kEStop) {
    s->faults |= kFaultEStop;
    s->local_parking = false;
    Enter(s, PlatformMode::kEStop, in, &out);
  }
  if (in.stop && IsRemoteMode(s->mode) && !s->local_parking) {
    s->local_parking = true;
    Enter(s, PlatformMode::kParking, in, &out);
  }

  switch (s->mode) {
    case PlatformMode::kPowerUp:
      Enter(s, PlatformMode::kIdle, in, &out);
      break;
    case PlatformMode::kIdle:
      if (in.request == ModeRequest::kEngage && !in.stop) {
        s->command_seen = false;
        s->engaged_at = in.t;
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
      if (in.t - s->mode_since >= p.park_duration && Settled(p, in)) {
        s->local_parking = false;
        Enter(s, PlatformMode::kIdle, in, &out);
      }
      break;
    case PlatformMode::kFault:
    case PlatformMode::kEStop:
      if (in.request == ModeRequest::kReset) {
        if (brake_latched) {
          // Braked where the pose (or the drives) was lost; both are back: park from there on
          // the local law.
          s->faults = 0;
          s->local_parking = true;
          Enter(s, PlatformMode::kParking, in, &out);
        } else if (s->braked) {
          s->faults = 0;  // parked on the brakes
          Enter(s, PlatformMode::kIdle, in, &out);
        }
      }
      break;
  }

  // Command supervision while the controller is in charge.
  if (IsRemoteMode(s->mode) && !(s->mode == PlatformMode::kParking && s->local_parking)) {
    if (in.command_bad) {
      Fault(s, kFaultBadCommand, in, &out);
    } else if (!s->command_seen) {
      // Timed from the engage: neither ENGAGING -> ENGAGED nor a PARK restarts it.
      if (in.t - s->engaged_at > p.startup_timeout) Fault(s, kFaultNeverStarted, in, &out);
    } else if (!in.command_fresh) {
      Fault(s, kFaultCommandTimeout, in, &out);
    }
  }

  const PoseReference to_park = BlendReferences(
      StillReference(s->local_from), StillReference(p.park_pose), in.t, s->mode_since,
      s->mode == PlatformMode::kParking ? p.park_duration : p.fallback_duration);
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
        out.local_reference = to_park;
      } else {
        out.source = ForceSource::kRemote;
      }
      break;
    case PlatformMode::kFault:
    case PlatformMode::kEStop:
      if ((s->faults & kBrakeFaults) != 0 || s->braked) {
        out.source = ForceSource::kBrakes;  // parked (or no trusted pose): hold on the brakes
      } else {
        out.source = ForceSource::kLocal;
        out.local_reference = to_park;
      }
      break;
  }
  return out;
}

bool IsRemoteMode(PlatformMode m) {
  return m == PlatformMode::kEngaging || m == PlatformMode::kEngaged || m == PlatformMode::kParking;
}

}  // namespace stewart
