# idl/record/: what BRIDS writes to disk (saved policies, recorded logs), protobuf; no DDS.
brids_proto_library(brids_record_proto PROTOS policy.proto log.proto)
