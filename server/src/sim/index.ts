export { DEFAULT_SIM_CAMERA, type SimCamera, type SimMessage, type SimOptions, type SimTarget, SimWorld } from './sim-world.ts';
export * from './paths.ts';
export { driveCoordinator, type DriveLog, type DriveOptions } from './drive.ts';
export { hubWsUrl, playRealtime, WsCamera, type WsCameraOptions } from './ws-camera.ts';
export { connectClient, HubClient, type HubMessage } from './hub-client.ts';
