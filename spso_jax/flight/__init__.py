"""The flight: dynamic re-planning (SPSO-DPP), threat motion, prediction."""
