"""Timing models: MCU cost model, operation counting, soft IIC (transaction and line level)."""
