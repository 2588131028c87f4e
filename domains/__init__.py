"""The shipped PDDL domains, installed as package data of fss_sat (see fss_sat.shipped)."""
