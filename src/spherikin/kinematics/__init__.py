"""Kinematics of one pose: the loop equations (velocity), instant poles, singularities."""
