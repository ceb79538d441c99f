"""The data calibration and diagnosis read: tensile datasets and test conditions."""
