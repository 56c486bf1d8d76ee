# Query: a point 10cm above the blue block.
affordance_map = get_empty_affordance_map()
block = parse_query_obj('blue block')
(min_x, min_y, min_z), (max_x, max_y, max_z) = block.aabb
center_x, center_y, center_z = block.position
z = max_z + 3
affordance_map[center_x, center_y, z] = 1
ret_val = affordance_map
