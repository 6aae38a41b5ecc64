namespace palp::mapping { int mapping_placeholder_ = 0; }
