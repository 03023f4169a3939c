detail: ''
exit_code: 0
node: /agent_3/controller
state: DONE
