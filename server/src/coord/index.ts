export {
  Coordinator,
  CoordinatorError,
  toHandoffEvent,
  type CameraCommand,
  type CameraStatus,
  type CoordCameraState,
  type CoordEvent,
  type CoordinatorOptions,
  type FrameStage,
  type StepResult,
  type TrackInfo,
} from './coordinator.ts';
export {
  type CoordinatorSettings,
  type CoordinatorSettingsPatch,
  DEFAULT_COORDINATOR_SETTINGS,
  mergeSettings,
  type TrackingSettings,
} from './settings.ts';
export { ClockSync, type ClockSample, type ClockSyncOptions } from './clock-sync.ts';
export { buildSlots, DOWNWARD_R, type Edge, type Slot, validateGrid } from './grid.ts';
export { invertPose, type Pose3, transformPoint, type Vec3 } from '@roundel/geometry';
export { createCoordinator, type CoordinatorInit, type CoordinatorPort, type CoordOutput, slotPoses } from './port.ts';
export { Recorder, type RecorderOptions, type RecordingSummary } from './recorder.ts';
export {
  type CameraRegistration,
  type FloorPose,
  floorPoseOf,
  floorPointOfDetection,
  type OverlapProgress,
  pose3Of,
  Registration,
  type RegistrationOptions,
  type RegistrationResult,
} from './registration.ts';
export {
  createRegistrationControl,
  RegistrationNotReadyError,
  RegistrationSession,
  toRegistrationMessage,
} from './registration-session.ts';
