"""Golden WCNF encodings of the shipped problems, installed as package data of fss_sat."""
