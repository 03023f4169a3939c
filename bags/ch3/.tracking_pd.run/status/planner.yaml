detail: ''
exit_code: 0
node: /planner
state: DONE
