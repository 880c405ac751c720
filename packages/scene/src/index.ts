export type {
  CameraModel,
  Ellipse,
  PlanarKind,
  RenderedFrame,
  RoundelCode,
  ScenePlanar,
  TruthCircleGrid,
  TruthMarker,
  Vec2,
  Vec3,
} from './types.ts';
export {
  validateCamera,
  makeCamera,
  distortNormalized,
  projectPoint,
  undistortNormalized,
  undistortPixel,
  maxValidRadius,
  undistortionGrid,
} from './camera.ts';
export { renderScene, castRay, objectBBox, floorTextureValue, type RenderOptions } from './render.ts';
export {
  prepareObject,
  prepareCode,
  canonicalRotation,
  circleGridLayout,
  DEFAULT_INNER_DIAMETER_M,
  DEFAULT_OUTER_DIAMETER_M,
} from './objects.ts';
export { polygonMomentEllipse, planeYaw } from './truth.ts';
export { createRng, type Rng } from './random.ts';
export {
  rotationFromTiltYaw,
  rotationFromTiltYaw as poseFromAngles,
  facingCamera,
  lookAt,
  alignZ,
  axisAngle,
  mat3Mul,
  column,
} from './pose.ts';
export {
  encodePNG,
  decodePNG,
  writePNG,
  encodeJPEG,
  decodeJPEG,
  jpegRoundTrip,
  writeJPEG,
  y4mHeader,
  y4mFileSize,
  writeY4M,
  Y4MWriter,
  writeTruthJSON,
  type Y4MOptions,
} from './io.ts';
export { gaussianBlur, lineMotionBlur } from './degrade.ts';
export { randomMarkerScene, randomMarkerScene as randomScene, type RandomSceneOptions, type RandomScene } from './random-scene.ts';
export * from './multicam.ts';
export * from './robots-sequence.ts';
export { renderReflectanceFrame, type LevelMap, type ReflectanceFrame } from './render.ts';
export { srgbToLinear, linearToSrgb, checkTone, toneFunction, inverseTone, normalCdf, blurredEdgeShiftPx, type ToneCurve } from './tone.ts';
export {
  unsharpMask,
  unsharpOvershoot,
  bayerChannel,
  bayerMosaic,
  demosaicBilinear,
  lumaOfRGB,
  jpeg420RoundTrip,
  compositeMovingLayer,
  rollingShutterTime,
  type LayerMotion,
} from './camera-ops.ts';
export { renderPhoto, type PhotoOptions, type PhotoFrame, type RGB } from './photo.ts';
export { inkSpread, cutOut, onRobotBody, withGuideCircle, touchingClutter, greyPrint } from './print.ts';
export {
  photoScene,
  PHOTO_CONDITIONS,
  COMBINED_CONDITIONS,
  ALL_CONDITIONS,
  type PhotoCondition,
  type PhotoScene,
  type PhotoSceneOptions,
} from './photo-scene.ts';
