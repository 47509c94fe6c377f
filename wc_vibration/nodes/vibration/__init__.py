"""The vibration node, composed: :mod:`.node` wires the parts it owns, each a module and a class of its own.

==================  ================================================================================
node                VibrationNode (the wiring, the 1 Hz housekeeping, restarts) and ``main``
declaration         the parameters declared from their table; the start-up Settings
parameters          the parameter table (rclpy-free, held against docs/node.md)
switching           the parameter callbacks: presets expanded, models checked, switches applied
cushion_params      the switching rules (rclpy-free)
parameter_requests  the parameter service that sets the cushion group as one step
model               what parts share: the model in use (LiveModel), the stream's facts (Stream)
inputs              subscriptions and the per-sample path (stamp gate, clock, model, outputs)
exposure            ~/exposure/*: ISO 2631-1 figures of the model and the measured channels
statuses            the exposure statuses as messages (pure functions)
transmissibility    ~/transmissibility/model and /estimate, ~/cushion
calibration         ~/transmissibility/measured, ~/calibrate, ~/calibration
live_calibration    what the calibration worker computes (rclpy-free)
report              ~/report
diagnostics         /diagnostics
==================  ================================================================================
"""
