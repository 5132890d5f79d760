"""The paper's humanoid: measures.py (its support models, every link's DRME, the DRMSI), walker.py
(the C walker: its table, parameters and invariants), gait.py (one walk and its summary) and
search.py (the search of walker parameters toward a gait)."""
