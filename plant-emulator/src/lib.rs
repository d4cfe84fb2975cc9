//! Plant emulator for the GRC 750 kW wind turbine.
