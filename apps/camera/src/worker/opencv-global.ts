// Stands in for '@techstark/opencv-js' in the Vite build: the calibration worker has already run opencv.js as a classic
// script (which sets self.cv) before @roundel/calibration's loadOpenCV would import it.
export default (globalThis as { cv?: unknown }).cv;
