"""The paper's experiments, above the benchmark: ``ppnet report`` (:mod:`.reproduce`, every
table and figure of the paper beside the paper's numbers; :mod:`.names`, its scales and parts)
and the network studies of Tables I-III (:mod:`.study`)."""
