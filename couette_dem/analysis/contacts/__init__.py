"""Analysis of contact forces: the snapshots' pairs and walls, the strong network and fabric, the
force distribution against the fiber bundle model.

Modules
-------
pairs
    The rows of one snapshot's pair- and wall-contact dumps (``PairContacts``,
    ``WallContacts``) and the conventions of the subpackage.
balance
    Newton's third law on one snapshot's rows: per-atom loads, the plate's torque, the walls'
    support.
tensors
    The cylindrical basis, the fabric tensor, the annular control volume, the Love-Weber stress.
distribution
    P(f/<f>) and its tail: rates with snapshot-bootstrap intervals, the comparison with the
    random fiber bundle's loads.
network
    The strong network, its shares and its chains (count_strong_chains), the fabric and stress
    of a set of snapshots, the band.
statistics
    A whole run: :func:`~couette_dem.analysis.contacts.statistics.analyze`, the cell geometry,
    the torque check.
"""
