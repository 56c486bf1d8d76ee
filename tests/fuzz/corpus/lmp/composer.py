movable = parse_query_obj('gripper')
execute(movable, affordance_map=m, velocity_map=m)
