# coordinator/
