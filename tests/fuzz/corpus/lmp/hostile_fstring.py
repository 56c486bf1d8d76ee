ret_val = f'{m.__class__}'
