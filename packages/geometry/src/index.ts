export type { CameraModel, Ellipse, Vec2, Vec3 } from './types.ts';
export {
  validateCamera,
  idealCamera,
  defaultCameraModel,
  DEFAULT_HFOV_DEG,
  projectPoint,
  distortNormalized,
  normalizedToPixel,
  undistortPixel,
  undistortPixelToPixel,
  cameraModelOf,
} from './camera.ts';
export { ellipseToConic, conicToEllipse, sampleEllipse, fitConic, fitEllipse } from './conic.ts';
export { ellipseToPose, circleCandidates, normalizedConic, type CirclePose, type EllipseToPoseOptions } from './circle-pose.ts';
export { projectCircle, planeAxes } from './circle-image.ts';
export { homographyDLT, applyHomography, invert3, planeFromFourMarkers, imageToFloor, type FloorPlane } from './homography.ts';
export { fitRigid2D, fitSimilarity2D, fitRigid3D, quaternionToMatrix } from './fit.ts';
export {
  type Pose3,
  identityPose,
  composePose,
  invertPose,
  transformPoint,
  transformDirection,
  rotationFromYawPitchRoll,
  yawPitchRollFromRotation,
  rotationFromAxisAngle,
  rotationAngleBetween,
  fuseGaussian,
  rotateVariance,
} from './frames.ts';
export {
  type Mat3,
  dot3,
  cross3,
  add3,
  sub3,
  scale3,
  norm3,
  normalize3,
  identity3,
  transpose3,
  mul3,
  mulVec3,
  det3,
  adjugate3,
  eigenSymmetric,
  svd3,
  solveLinear,
} from './linalg.ts';
export { floorFootprint } from './footprint.ts';
export { quaternionFromMatrix } from './quaternion.ts';
export { mulberry32 } from './random.ts';
