"""Closed-loop harness for wmr_plant.fmu and wmr_controller.fmu on fmpy's FMU2Slave API."""
