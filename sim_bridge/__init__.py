"""MuJoCo iCub simulator bridge."""
