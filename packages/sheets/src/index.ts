export { type Page, type Shape, type PaperName, papers, pageMarginMm, scaleBar, textWidthEm } from './page.ts';
export {
  markerSheet,
  calibrationSheet,
  defaultMarkerSheet,
  defaultCalibrationSheet,
  cutGapMm,
  type MarkerSheetOptions,
  type CalibrationSheetOptions,
} from './sheets.ts';
export { pageToSVG } from './svg.ts';
export { pagesToPDF, ptPerMm, kappa } from './pdf.ts';
export { idMarkerSheet, idCodes, codeSectors, defaultIdMarkerSheet, type IdMarkerSheetOptions } from './idsheets.ts';
